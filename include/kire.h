/*
 * kire.h — Kire's public C interface: video of a person -> 3D skeleton
 * motion with kire (snap), written as BVH or VMD (MikuMikuDance).
 *
 * This is the only header a program needs: `#include <kire.h>`, link with
 * `pkg-config --cflags --libs kire`. It is read like sqlite3.h: each
 * section is one stage of the pipeline, each declaration says its units,
 * axes, ownership and how it fails.
 *
 *   video ──kire_track_video──▶ kire_landmarks ──kire_fit_motion──▶ kire_motion
 *   kire_motion ──kire_emphasize──▶ kire_motion ──kire_bvh_write / VMD──▶ file
 *   kire_convert does all of it in one call; kire_convert_bvh starts from a BVH.
 *
 * Rules that hold for every call:
 *  - Errors: every call that can fail returns a kire_status (KIRE_OK = 0)
 *    and, given a non-NULL kire_error, writes a one-line message into it
 *    that names the problem and what to do. The library never prints,
 *    never exits and never changes process-wide state of the host (signal
 *    handlers, FFmpeg's log level) unless a call below says it does.
 *  - Options: each stage takes an options struct; fill it with its
 *    `_default` function first, then change fields. A NULL options
 *    pointer means the defaults.
 *  - Ownership: one verb pair for every life cycle: what owns memory is
 *    made by an `_alloc` (or a reader, `_read`, or a stage that fills an
 *    output struct) and released by its `_free`, which accepts a zeroed
 *    or already-freed struct. Outputs are zeroed first, so `_free` is
 *    safe after a failed call too. Nothing is reference-counted.
 *  - Units and axes: metres, seconds, radians; Kire's world is
 *    right-handed, Y up, the floor at Y = 0, a character facing the camera
 *    faces +Z with its left side at +X. File units (BVH centimetres, MMD
 *    units, degrees) appear only inside the readers and writers.
 *  - Outputs are written atomically: a temporary file in the destination
 *    folder, moved into place when complete; an existing file is kept
 *    unless `overwrite` is set; nothing half-written is ever left.
 *  - Threads: calls on different objects may run on different threads at
 *    once; one object is never used by two threads at a time. Progress
 *    callbacks run on the calling thread.
 */
#ifndef KIRE_H
#define KIRE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Marks what the shared library exports (everything declared here). */
#if defined(KIRE_BUILDING) && defined(__GNUC__)
#define KIRE_API __attribute__((visibility("default")))
#else
#define KIRE_API
#endif

/* ======================================================================
 * Version
 * ==================================================================== */

/* The version this header belongs to (semantic versioning: a new MAJOR
 * breaks the interface; the shared library's SONAME carries it). */
#define KIRE_VERSION_MAJOR 0
/* Minor version: additions that keep the interface. */
#define KIRE_VERSION_MINOR 2
/* Patch version: fixes only. */
#define KIRE_VERSION_PATCH 0
/* The version as a string, "MAJOR.MINOR.PATCH". */
#define KIRE_VERSION_STRING "0.2.0"
/* The version as one number, MAJOR * 10000 + MINOR * 100 + PATCH. */
#define KIRE_VERSION_NUMBER (KIRE_VERSION_MAJOR * 10000 + KIRE_VERSION_MINOR * 100 + KIRE_VERSION_PATCH)

/* The version of the library linked at run time ("0.2.0"): compare with
 * KIRE_VERSION_STRING to catch a header/library mismatch. Static storage. */
KIRE_API const char *kire_version(void);

/* ======================================================================
 * Errors
 * ==================================================================== */

/* What went wrong. Each has a fixed exit code in the CLI (README). */
typedef enum kire_status {
    KIRE_OK = 0,
    KIRE_ERR_ARG,          /* bad argument or option value */
    KIRE_ERR_NOMEM,        /* out of memory */
    KIRE_ERR_IO,           /* file missing, unreadable or unwritable */
    KIRE_ERR_FORMAT,       /* input file is malformed or not the format expected */
    KIRE_ERR_MODEL,        /* model file missing, corrupt or inconsistent */
    KIRE_ERR_UNSUPPORTED,  /* valid input using a feature Kire does not handle */
    KIRE_ERR_NO_PERSON,    /* no person found in the input */
    KIRE_ERR_INTERRUPTED,  /* cancelled by the caller (a progress callback returned non-zero) */
    KIRE_ERR_BACKEND,      /* a third-party library failed */
    KIRE_ERR_EXISTS,       /* output exists and overwriting was not allowed */
    KIRE_STATUS_COUNT
} kire_status;

/* Size of kire_error's message buffer, bytes with the NUL. */
#define KIRE_ERROR_MSG_MAX 512

/* The error record a failing call fills: its status and a one-line,
 * NUL-terminated UTF-8 message ("clip.mp4: no person found ..."). */
typedef struct kire_error {
    kire_status code;
    char msg[KIRE_ERROR_MSG_MAX];
} kire_error;

/* Short fixed description of a status ("malformed input", ...); static storage. */
KIRE_API const char *kire_status_str(kire_status s);
/* The process exit code the CLI uses for a status (README, "Exit codes"). */
KIRE_API int kire_status_exit_code(kire_status s);
/* Sets err (if non-NULL) to KIRE_OK with an empty message. */
KIRE_API void kire_error_clear(kire_error *err);
/* Fills err (if non-NULL) with code and a printf-style message (cut to
 * KIRE_ERROR_MSG_MAX); returns code. For callbacks that fail. */
KIRE_API kire_status kire_error_set(kire_error *err, kire_status code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Progress of a long call, handed to a kire_progress_fn. */
typedef struct kire_progress {
    const char *stage;      /* "tracking", "overlay", ... (static storage) */
    int64_t frame;          /* frames done */
    int64_t total;          /* expected frames, 0 if unknown */
    double elapsed;         /* seconds since the stage began */
    double media_time;      /* seconds of video done */
} kire_progress;

/* Called every few frames on the calling thread. Return non-zero to cancel:
 * the call then stops, writes nothing and returns KIRE_ERR_INTERRUPTED. */
typedef int (*kire_progress_fn)(void *user, const kire_progress *p);

/* ======================================================================
 * Motion: the skeleton and its animation, the one type every stage passes
 * ==================================================================== */

/* Longest joint name, bytes with the NUL. */
#define KIRE_NAME_MAX 64

/* BVH channel codes (kire_skeleton.channel). */
enum { KIRE_CH_XPOS = 0, KIRE_CH_YPOS, KIRE_CH_ZPOS, KIRE_CH_XROT, KIRE_CH_YROT, KIRE_CH_ZROT };

/* A skeleton: joints listed parents before children (parent[0] = -1, the
 * root). Arrays have n_joints entries, owned by the motion holding it. */
typedef struct kire_skeleton {
    int n_joints;
    char (*name)[KIRE_NAME_MAX];
    int *parent;                 /* [J] */
    float (*offset)[3];          /* [J] rest offset from the parent, metres */
    uint8_t *has_end;            /* [J] joint has an End Site */
    float (*end_offset)[3];      /* [J] End Site offset, metres */
    uint8_t *n_channels;         /* [J] number of BVH channels (0..6) */
    uint8_t (*channel)[6];       /* [J] channel codes in file order */
} kire_skeleton;

/* A motion: frames x joints in flat arrays, local_pos[(f*J + j)*3 + c]
 * (metres) and local_rot[(f*J + j)*4 + c] (unit quaternions w, x, y, z,
 * Hamilton product, v' = q v q*). The root's local position is its world
 * position; another joint's is its rest offset unless its BVH channels
 * animate it. Release with kire_motion_free. */
typedef struct kire_motion {
    kire_skeleton skel;
    int n_frames;
    double frame_time;           /* seconds per frame */
    double file_unit;            /* metres per unit of the file it came from (1 if made by Kire) */
    float *local_pos;            /* [F][J][3] metres */
    float *local_rot;            /* [F][J][4] */
} kire_motion;

/* Allocates a skeleton of n_joints (zeroed; roots everywhere until set).
 * KIRE_ERR_ARG for n_joints outside 1..4096, KIRE_ERR_NOMEM. */
KIRE_API kire_status kire_skeleton_alloc(kire_skeleton *s, int n_joints, kire_error *err);
/* Releases a skeleton's arrays (not needed for one inside a kire_motion). */
KIRE_API void kire_skeleton_free(kire_skeleton *s);
/* Index of the joint named name, or -1. */
KIRE_API int kire_skeleton_find(const kire_skeleton *s, const char *name);
/* A motion of n_frames on a copy of skel, every frame at rest (rest local
 * positions, identity rotations). KIRE_ERR_ARG, KIRE_ERR_NOMEM. */
KIRE_API kire_status kire_motion_alloc(kire_motion *m, const kire_skeleton *skel, int n_frames, double frame_time,
                              kire_error *err);
/* Releases m's arrays and zeroes it; NULL and zeroed motions are fine. */
KIRE_API void kire_motion_free(kire_motion *m);
/* A deep copy of src into dst (allocated). KIRE_ERR_NOMEM. */
KIRE_API kire_status kire_motion_copy(kire_motion *dst, const kire_motion *src, kire_error *err);
/* The same motion at another frame rate (1..1000 fps): output frame k is
 * the input at time k / fps (positions linear, rotations slerped), over the
 * input's duration. KIRE_ERR_ARG for a bad rate or an empty motion. */
KIRE_API kire_status kire_motion_resample(const kire_motion *in, double fps, kire_motion *out, kire_error *err);
/* Forward kinematics: world positions world_pos[F][J][3] (metres) and, if
 * world_rot is non-NULL, world rotations world_rot[F][J][4]; the caller
 * allocates both. Without world_rot a work buffer is allocated inside:
 * KIRE_ERR_NOMEM (world_pos untouched) is then its only failure. */
KIRE_API kire_status kire_motion_fk(const kire_motion *m, float *world_pos, float *world_rot);
/* World positions of End Sites end_pos[F][J][3] (zeros for joints without
 * one), from kire_motion_fk's two outputs. */
KIRE_API void kire_motion_fk_ends(const kire_motion *m, const float *world_pos, const float *world_rot, float *end_pos);

/* Kire's own skeleton (joint order = BVH order; kire_joint_names):
 *   Hips > Spine > Chest > Neck > Head
 *                  Chest > LeftShoulder > LeftArm > LeftForeArm > LeftHand  (and Right...)
 *   Hips > LeftUpLeg > LeftLeg > LeftFoot > LeftToeBase                   (and Right...)
 * Rest pose: T-pose facing +Z, Y up, arms along +-X. */
enum {
    KIRE_J_HIPS = 0, KIRE_J_SPINE, KIRE_J_CHEST, KIRE_J_NECK, KIRE_J_HEAD,
    KIRE_J_LSHOULDER, KIRE_J_LARM, KIRE_J_LFOREARM, KIRE_J_LHAND,
    KIRE_J_RSHOULDER, KIRE_J_RARM, KIRE_J_RFOREARM, KIRE_J_RHAND,
    KIRE_J_LUPLEG, KIRE_J_LLEG, KIRE_J_LFOOT, KIRE_J_LTOE,
    KIRE_J_RUPLEG, KIRE_J_RLEG, KIRE_J_RFOOT, KIRE_J_RTOE,
    KIRE_J_COUNT
};

/* Names of Kire's joints, by KIRE_J_* ("Hips", "Spine", ..., "RightToeBase"). */
KIRE_API extern const char *const kire_joint_names[KIRE_J_COUNT];

/* ======================================================================
 * BVH files
 * ==================================================================== */

/* How kire_bvh_read reads. */
typedef struct kire_bvh_read_opts {
    double unit;   /* metres per file unit; 0 = guess from the skeleton's size (README, "BVH files") */
} kire_bvh_read_opts;

/* How kire_bvh_write writes. */
typedef struct kire_bvh_write_opts {
    double unit;   /* metres per file unit; 0 = the motion's file_unit */
    int overwrite; /* replace an existing regular file */
} kire_bvh_write_opts;

/* Reads any BVH: 3 or 6 channels on any joint, any rotation order, End
 * Sites, any frame rate, into out (release with kire_motion_free).
 * opts may be NULL. KIRE_ERR_IO (missing, a folder or pipe), KIRE_ERR_FORMAT
 * with "file:line: what was expected". */
KIRE_API kire_status kire_bvh_read(const char *path, const kire_bvh_read_opts *opts, kire_motion *out, kire_error *err);
/* The same from text[0..len) in memory; name is used in messages. */
KIRE_API kire_status kire_bvh_parse(const char *text, size_t len, const char *name, const kire_bvh_read_opts *opts,
                           kire_motion *out, kire_error *err);
/* Writes m as BVH (atomically), keeping its skeleton, joint order and
 * channels; Euler angles stay continuous from frame to frame. opts may be
 * NULL. KIRE_ERR_EXISTS, KIRE_ERR_IO. */
KIRE_API kire_status kire_bvh_write(const char *path, const kire_motion *m, const kire_bvh_write_opts *opts,
                           kire_error *err);

/* ======================================================================
 * Tracking: video -> body landmarks (BlazePose GHUM 3D, 33 points)
 * ==================================================================== */

/* Number of BlazePose landmarks (README lists them). */
#define KIRE_POSE_N 33

/* BlazePose landmark indices (MediaPipe's order; kire_landmark_names). */
typedef enum kire_landmark {
    KIRE_LM_NOSE = 0, KIRE_LM_LEFT_EYE_INNER = 1, KIRE_LM_LEFT_EYE = 2, KIRE_LM_LEFT_EYE_OUTER = 3,
    KIRE_LM_RIGHT_EYE_INNER = 4, KIRE_LM_RIGHT_EYE = 5, KIRE_LM_RIGHT_EYE_OUTER = 6, KIRE_LM_LEFT_EAR = 7,
    KIRE_LM_RIGHT_EAR = 8, KIRE_LM_MOUTH_LEFT = 9, KIRE_LM_MOUTH_RIGHT = 10, KIRE_LM_LEFT_SHOULDER = 11,
    KIRE_LM_RIGHT_SHOULDER = 12, KIRE_LM_LEFT_ELBOW = 13, KIRE_LM_RIGHT_ELBOW = 14, KIRE_LM_LEFT_WRIST = 15,
    KIRE_LM_RIGHT_WRIST = 16, KIRE_LM_LEFT_PINKY = 17, KIRE_LM_RIGHT_PINKY = 18, KIRE_LM_LEFT_INDEX = 19,
    KIRE_LM_RIGHT_INDEX = 20, KIRE_LM_LEFT_THUMB = 21, KIRE_LM_RIGHT_THUMB = 22, KIRE_LM_LEFT_HIP = 23,
    KIRE_LM_RIGHT_HIP = 24, KIRE_LM_LEFT_KNEE = 25, KIRE_LM_RIGHT_KNEE = 26, KIRE_LM_LEFT_ANKLE = 27,
    KIRE_LM_RIGHT_ANKLE = 28, KIRE_LM_LEFT_HEEL = 29, KIRE_LM_RIGHT_HEEL = 30, KIRE_LM_LEFT_FOOT_INDEX = 31,
    KIRE_LM_RIGHT_FOOT_INDEX = 32,
} kire_landmark;

/* Names of the 33 landmarks, MediaPipe's ("nose", ..., "right_foot_index"). */
KIRE_API extern const char *const kire_landmark_names[KIRE_POSE_N];

/* BlazePose landmark model sizes: lite (fastest), full (default), heavy. */
typedef enum kire_pose_model_kind {
    KIRE_POSE_LITE = 0,
    KIRE_POSE_FULL = 1,
    KIRE_POSE_HEAVY = 2
} kire_pose_model_kind;

/* Which neural-network kernels run the models. */
typedef enum kire_nn_backend {
    KIRE_NN_AUTO = 0,      /* XNNPACK when available and the graph maps, else reference */
    KIRE_NN_REFERENCE,     /* Kire's plain-C kernels */
    KIRE_NN_XNNPACK        /* XNNPACK; KIRE_ERR_UNSUPPORTED where it was not built in */
} kire_nn_backend;

/* The pose estimator's settings (MediaPipe's pose_landmark_cpu options). */
typedef struct kire_pose_opts {
    kire_pose_model_kind model;    /* default FULL */
    const char *model_dir;         /* folder with the .tflite files; NULL = kire_default_model_dir() */
    float min_detection_confidence;/* detector score threshold, default 0.5 */
    float min_tracking_confidence; /* pose presence threshold, default 0.5 */
    int static_image_mode;         /* 1: detect on every frame, no smoothing */
    int smooth_landmarks;          /* default 1 */
    int enable_segmentation;       /* default 0 */
    int smooth_segmentation;       /* default 1 */
    int threads;                   /* 0 = all CPUs this process may run on */
    kire_nn_backend backend;       /* default AUTO */
    int second_look;               /* KIRE_POSE_LOOK_*: the landmark model run a second time each frame and the
                                      two estimates averaged (default KIRE_POSE_LOOK_ONCE, MediaPipe's) */
} kire_pose_opts;

/* kire_pose_opts.second_look values. Two looks disagree most where the
 * model is unsure (legs crossing, a side view): their mean trembles less
 * and swaps left and right less often, for about 1.8x the tracking time
 * (the detector's look, 720p, two cores). */
enum {
    KIRE_POSE_LOOK_ONCE = 0,     /* one run a frame */
    KIRE_POSE_LOOK_MIRROR = 1,   /* again on the crop mirrored left to right (labels mirrored back) */
    KIRE_POSE_LOOK_DETECTOR = 2  /* again on the person detector's crop of the same person */
};

/* Fills o with the defaults above. */
KIRE_API void kire_pose_opts_default(kire_pose_opts *o);
/* "lite", "full" or "heavy"; static storage. */
KIRE_API const char *kire_pose_model_name(kire_pose_model_kind k);
/* The folder models are read from when kire_pose_opts.model_dir is NULL:
 * $KIRE_MODEL_DIR when set, else the first that holds pose_detection.tflite
 * of ../share/kire/models beside the loaded libkire (or kire program), the
 * installed PREFIX/share/kire/models and the build tree's models/. Static
 * storage (or the environment's). */
KIRE_API const char *kire_default_model_dir(void);

/* A rotated rectangle in pixels: centre, size, rotation (radians,
 * clockwise on screen since y points down). */
typedef struct kire_rect {
    float cx, cy, w, h, angle;
} kire_rect;

/* One frame's pose. Image landmarks: x, y in pixels of the upright frame
 * (origin top-left, y down), z in x's pixel scale relative to the hips,
 * smaller = nearer; world landmarks: metres from the hip centre, x to the
 * image's right, y down, z away from the camera (MediaPipe's axes);
 * visibility and presence in [0, 1]. */
typedef struct kire_pose_result {
    int present;                       /* 0: no person this frame */
    float image[KIRE_POSE_N][5];       /* x px, y px, z (x's scale), visibility, presence */
    float world[KIRE_POSE_N][3];       /* metres */
    kire_rect roi;                     /* landmark crop used this frame */
    int detector_ran;                  /* 1 if the detector ran this frame */
    float score;                       /* pose flag (presence probability) */
    const float *mask;                 /* width*height in [0,1] when segmentation is on, else NULL;
                                          owned by the tracker, valid until the next frame */
} kire_pose_result;

/* An 8-bit RGB image: rows top to bottom, 3 bytes a pixel (R, G, B).
 * Images the library returns are released with kire_image_free. */
typedef struct kire_image {
    int width, height;
    int stride;        /* bytes per row, >= 3 * width */
    uint8_t *data;
} kire_image;

/* Releases img's pixels and zeroes it. */
KIRE_API void kire_image_free(kire_image *img);

/* A video's properties as decoded. */
typedef struct kire_video_info {
    int width, height;       /* of the frames as returned (after rotation) */
    int rotation;            /* degrees clockwise applied to the stored frames */
    double fps;              /* average frame rate (frames per second) */
    double duration;         /* seconds, 0 if unknown */
    int64_t frame_estimate;  /* expected number of frames, 0 if unknown */
    int is_image;            /* a still image (one frame) */
    char codec[32];
    char container[32];
} kire_video_info;

/* kire_track_opts.estimator: where the body's feature points come from. */
typedef enum kire_estimator {
    KIRE_ESTIMATOR_BLAZEPOSE = 0,  /* BlazePose's landmark model (default) */
    KIRE_ESTIMATOR_SILHOUETTE = 1  /* the seed's own: silhouette, centroid, principal axis, contour maxima and
                                      skin regions, lifted onto a body of kire_track_opts.body_height */
} kire_estimator;

/* kire_track_opts.silhouette: where the silhouette estimator's silhouette comes from. */
typedef enum kire_silhouette_source {
    KIRE_SILHOUETTE_MASK = 0,       /* BlazePose's segmentation mask (default) */
    KIRE_SILHOUETTE_BACKGROUND = 1  /* subtraction of a background estimated from the clip (the per-pixel median
                                       of frames spread over it: needs a still camera and a person who moves
                                       about); no learned model */
} kire_silhouette_source;

/* The silhouette estimator's five tracked points, in this order. */
enum { KIRE_SIL_HEAD = 0, KIRE_SIL_LEFT_HAND, KIRE_SIL_RIGHT_HAND, KIRE_SIL_LEFT_FOOT, KIRE_SIL_RIGHT_FOOT, KIRE_SIL_POINTS };

/* Names of the tracked points ("head", "left_hand", ...), as in --seed-points files. */
KIRE_API extern const char *const kire_silhouette_point_names[KIRE_SIL_POINTS];

/* One frame of the silhouette estimator (pixels, x right, y down). */
typedef struct kire_silhouette_frame {
    int width, height;
    const uint8_t *mask;           /* width*height, non-zero = person (the largest region) */
    double cx, cy;                 /* centroid */
    double axis_angle;             /* principal axis against +x, radians, y down */
    double axis_major, axis_minor; /* standard deviations along and across it */
    int n_contour;
    const int (*contour)[2];       /* the outer contour, 8-connected, in order */
    int n_maxima;
    float maxima[16][2];           /* local maxima of the distance-to-centroid curve, by prominence */
    int n_skin;
    float skin[8][2];              /* centres of skin-coloured regions other than the face */
    float point[KIRE_SIL_POINTS][2]; /* the tracked points (KIRE_SIL_HEAD, ...) */
    int found[KIRE_SIL_POINTS];    /* 1: seen this frame; 0: carried from the last frames with the body */
} kire_silhouette_frame;

/* The silhouette estimator's features of every frame of a clip, kept for
 * drawing (kire_track_opts.silhouette_out): frame[i] is tracking frame i
 * at time[i] seconds; its mask is NULL and its contour every second
 * point (owned here). Zero-initialise; release with
 * kire_silhouette_track_free. */
typedef struct kire_silhouette_track {
    int n_frames, capacity;
    double *time;                  /* [n_frames] seconds */
    kire_silhouette_frame *frame;  /* [n_frames]; n_contour 0 where nobody was found */
} kire_silhouette_track;

/* Releases t's arrays and zeroes it. */
KIRE_API void kire_silhouette_track_free(kire_silhouette_track *t);
/* The recorded frame nearest to time t (seconds), or NULL when t is more
 * than half a frame from every recorded one (or nothing is recorded). */
KIRE_API const kire_silhouette_frame *kire_silhouette_track_at(const kire_silhouette_track *t, double time);
/* Draws f on img: the contour (yellow), the centroid and principal axis
 * (green), the contour's maxima (red rings), the skin regions (pink) and
 * the five tracked points (filled when seen this frame: head white, left
 * orange, right blue). Lines are line_scale pixels per 480 of the image's
 * height wide (1 for a full-size overlay; more for a thumbnail that will
 * be shrunk). */
KIRE_API void kire_draw_silhouette(kire_image *img, const kire_silhouette_frame *f, float line_scale);

/* What the tracking stage hands a kire_frame_fn for every decoded frame in
 * range; every pointer is valid during the call only. */
typedef struct kire_track_frame {
    int64_t index;                 /* 0-based, counted from --start */
    double t;                      /* presentation time, seconds */
    const kire_image *image;       /* upright RGB frame */
    const kire_pose_result *result;
    const kire_video_info *video;  /* the source's size, rate, codec */
    const kire_silhouette_frame *silhouette; /* the silhouette estimator's features; NULL for BlazePose or
                                                when nobody is found */
} kire_track_frame;

/* Called for each tracked frame; a status other than KIRE_OK stops tracking
 * and is returned by kire_track_video (with err as the callback filled it). */
typedef kire_status (*kire_frame_fn)(void *user, const kire_track_frame *f, kire_error *err);

/* Tracking settings. */
typedef struct kire_track_opts {
    kire_pose_opts pose;
    double start, end;          /* seconds; end <= 0 = to the end */
    double fixed_timestep;      /* > 0: feed the filters t = (i+1)*step instead of the stream's times */
    kire_progress_fn progress;  /* may be NULL */
    void *progress_user;
    kire_frame_fn on_frame;     /* may be NULL */
    void *frame_user;
    const char *landmarks_out;  /* optional: write the landmarks as JSON here (README, "Landmark files") */
    int overwrite;              /* landmarks_out may replace an existing regular file */
    const char *source_name;    /* the "source" written in landmarks_out; NULL: the path */
    kire_estimator estimator;   /* KIRE_ESTIMATOR_BLAZEPOSE (default) or _SILHOUETTE */
    kire_silhouette_source silhouette; /* silhouette estimator: KIRE_SILHOUETTE_MASK (default) or _BACKGROUND */
    const char *seed_points;    /* silhouette estimator: optional JSON of the five points' pixels in the first
                                   frame, {"head": [x, y], "left_hand": ..., "right_foot": [x, y]} */
    double body_height;         /* silhouette estimator: the person's height, metres (0 = 1.70) */
    kire_silhouette_track *silhouette_out; /* silhouette estimator, optional: every frame's features are
                                              appended here (for overlays and plots) */
} kire_track_opts;

/* Fills o with the defaults (kire_pose_opts_default, whole clip). */
KIRE_API void kire_track_opts_default(kire_track_opts *o);

/* What tracking found. */
typedef struct kire_track_summary {
    int64_t frames, frames_with_person;
    int64_t first_person, last_person;  /* frame indices, -1 if none */
    int width, height;
    double fps, seconds;                /* source frame rate; seconds of wall time */
    double infer_ms;                    /* total model time */
    const char *backend;                /* kernels the landmark model ran on: "xnnpack" or "reference" */
    char backend_note[KIRE_ERROR_MSG_MAX]; /* why KIRE_NN_AUTO fell back to the reference kernels, "" if it did not */
    int64_t points_found[KIRE_SIL_POINTS]; /* silhouette estimator: frames in which each point was seen */
} kire_track_summary;

/* A clip's landmarks as flat arrays (frames x 33): image[f*33*5 + k*5 + c]
 * as kire_pose_result.image, world[f*33*3 + k*3 + c] metres; frames without
 * a person have present[f] = 0 and zeros. width, height and fps describe
 * the source and are used by kire_fit_motion: set them when filling one by
 * hand. Zero-initialise before the first use; release with
 * kire_landmarks_free. */
typedef struct kire_landmarks {
    int n_frames, capacity;
    int width, height;      /* frame size in pixels */
    double fps;             /* nominal frame rate of the source */
    double *time;           /* [F] seconds */
    uint8_t *present;       /* [F] */
    float *image;           /* [F][33][5] */
    float *world;           /* [F][33][3] */
} kire_landmarks;

/* Tracks the person through a video or still image (anything FFmpeg
 * reads). Landmarks are appended to lm when it is non-NULL (its width,
 * height and fps set from the source); opts may be NULL; sum may be NULL.
 * KIRE_ERR_IO (the video, or a model: see kire_default_model_dir),
 * KIRE_ERR_FORMAT (not a video), KIRE_ERR_MODEL (a corrupt model),
 * KIRE_ERR_INTERRUPTED. */
KIRE_API kire_status kire_track_video(const char *path, const kire_track_opts *opts, kire_landmarks *lm,
                             kire_track_summary *sum, kire_error *err);
/* Reads a landmark JSON file (`kire landmarks`' output) into lm (zeroed
 * first). KIRE_ERR_IO, KIRE_ERR_FORMAT with the line and column. */
KIRE_API kire_status kire_landmarks_read_json(const char *path, kire_landmarks *lm, kire_error *err);
/* Releases lm's arrays and zeroes it. */
KIRE_API void kire_landmarks_free(kire_landmarks *lm);

/* ======================================================================
 * Fitting: landmarks -> Kire's skeleton motion
 * ==================================================================== */

/* Body dimensions (metres) that define Kire's skeleton. */
typedef struct kire_body {
    double hip_half, torso, neck_head, shoulder_half, upper_arm, forearm, hand, thigh, shin, foot, ankle_height;
} kire_body;

/* Fills b with a 1.7 m adult's dimensions. */
KIRE_API void kire_body_default(kire_body *b);
/* Kire's skeleton (T-pose rest, BVH channels: 6 on the hips, 3 elsewhere)
 * for body b, into s (release with kire_skeleton_free). KIRE_ERR_NOMEM. */
KIRE_API kire_status kire_skeleton_make(const kire_body *b, kire_skeleton *s, kire_error *err);

/* kire_fit_opts.solver values. */
enum { KIRE_FIT_CLIP = 0, KIRE_FIT_PER_FRAME = 1 };

/* Fitting settings (README, "The whole-clip solve"). */
typedef struct kire_fit_opts {
    double fov_deg;        /* camera field of view across the image's longer side (default 60) */
    int root_motion;       /* 1 (default): hips travel through the world; 0: in place */
    double fps;            /* output frame rate; 0 = the landmarks' (source) rate */
    int solver;            /* KIRE_FIT_CLIP (default): the whole-clip solve; KIRE_FIT_PER_FRAME: each
                              frame on its own (Kire 0.1's fit, kept for comparison) */
    int trim;              /* 1: output only the frames from the first to the last with a person;
                              0 (default): the video's whole timeline, frame k at time k / fps */
    /* Per-frame fit only. */
    double root_smooth;    /* seconds, Gaussian sigma of the root depth track (default 0.2) */
    /* Whole-clip solve only. */
    double reproj_weight;  /* 0..1: how far each point moves toward its image ray (default 0.5) */
    double smooth_min_hz;  /* smoothing cutoff of a point at rest (default 1 Hz) */
    double smooth_max_hz;  /* cutoff of a point moving at smooth_speed (default 5 Hz; 1.4 times it at
                              twice smooth_speed or faster) */
    double smooth_speed;   /* m/s (default 1.5) */
    double root_depth_hz;  /* cutoff of the root's distance from the camera (default 0.8 Hz) */
    double accel_knee;     /* m/s^2: accelerations above it are smoothed less (robust), so a punch's
                              start and stop stay sharp (default 40) */
    int contacts;          /* 1 (default): plant feet in contact with the floor */
    int upright;           /* 1 (default): turn the clip about the camera so that the body stands upright on
                              average (a tilted camera; BlazePose's own lean, where the floor under a
                              travelling person shows it) */
    double max_gap;        /* seconds (default 0.5): a stretch without the person up to this long is bridged by
                              the solve; a longer one holds the last pose seen before it (none is invented) */
} kire_fit_opts;

/* Fills o with the defaults above. */
KIRE_API void kire_fit_opts_default(kire_fit_opts *o);

/* A pinhole camera, the one camera type of Kire (the fit's, the renderer's):
 * a world point p (metres) goes to camera axes q = R (p - pos) (x right,
 * y down, z forward) and to pixels (f q.x / q.z + cx, f q.y / q.z + cy). */
typedef struct kire_camera {
    int width, height;     /* image size, pixels */
    double f, cx, cy;      /* focal length and principal point, pixels */
    double pos[3];         /* camera centre in the world (m) */
    double R[3][3];        /* world -> camera rotation, R[row][col] */
} kire_camera;

/* Projects world point p (metres) to pixels px (x right, y down); returns 0
 * (px untouched) when p is not in front of the camera, else 1. */
KIRE_API int kire_camera_project(const kire_camera *c, const float p[3], float px[2]);

/* How many cuts kire_fit_info lists the times and shots of. */
#define KIRE_FIT_CUTS_LISTED 32

/* What the fit found, and the camera it used. */
typedef struct kire_fit_info {
    int first_frame, last_frame;   /* source frames with a person: first and last */
    int frames_with_person;
    double start_time;             /* source time (s) of output frame 0 */
    kire_camera camera;            /* the source camera in the motion's world (Y up), looking along -Z: level for
                                      the per-frame fit; the whole-clip solve turns it by its upright turn, less
                                      what the floor under the footprints gave back */
    double root_travel;            /* path length of the hips over the floor (m) */
    double height;                 /* standing height estimate (m) */
    int swaps_repaired;            /* frames whose left/right labels were swapped back */
    int contact_frames;            /* heel-frames planted, summed over both feet */
    int gap_frames;                /* frames between the first and last with a person that had none */
    int long_gaps, held_frames;    /* gaps longer than max_gap, and the frames held at the last pose (theirs and
                                      those of any gap before a cut) */
    int cuts;                      /* places where the person jumped across the picture (a cut in the video, or
                                      someone else tracked): the whole-clip solve smooths nothing across them */
    double cut_time[KIRE_FIT_CUTS_LISTED]; /* source times (s) of the first cuts, as many as cuts (at most
                                              KIRE_FIT_CUTS_LISTED) */
    double shot_turn_deg[KIRE_FIT_CUTS_LISTED]; /* how far the shot from each listed cut on was turned about
                                              the vertical (degrees, about +Y through the origin) to face as
                                              the shot before it left off, */
    double shot_shift[KIRE_FIT_CUTS_LISTED][3]; /* then moved (m): onto its own floor, and over it to start
                                              where the shot before it left off. Its camera is camera so
                                              turned and moved (kire_fit_camera_at). The shots after the
                                              last listed cut move with it */
    double floor_offset;           /* height of the floor found under the feet, before it was moved to Y = 0 */
    double lean_deg;               /* how far the clip was turned to stand upright on average (degrees) */
    double floor_level_deg;        /* of that turn, how much the floor under the feet gave back as the body's
                                      own lean rather than the camera's pitch or roll (degrees; 0: no travel in
                                      depth or across the picture) */
} kire_fit_info;

/* The camera that saw source time t (s) of a fit: info's camera, turned and
 * moved with the shot t is in (kire_fit_info.shot_turn_deg, .shot_shift). */
KIRE_API void kire_fit_camera_at(const kire_fit_info *info, double t, kire_camera *cam);

/* Where a fitted skeleton puts BlazePose's hip points (out: left, right), from one frame's world
 * joint positions wp (Kire's joints, KIRE_J_COUNT x 3 floats, as kire_motion_fk gives them; m): the
 * fit turns the thighs about the hip joints' centres, which lie inside and above BlazePose's hip
 * points, and this undoes that step (for measuring a fit against the landmarks, as the reprojection
 * does). */
KIRE_API void kire_fit_hip_points(const float *wp, float out[2][3]);

/* Fits Kire's skeleton to the landmarks, at a uniform frame rate, into out
 * (release with kire_motion_free). Output frame k is at source time
 * start_time + k / fps, start_time being the first frame's (the video's
 * timeline) or, with trim, the first frame with a person; frames before the
 * first and after the last with a person hold the nearest pose; gaps up to
 * opts.max_gap are bridged, longer ones (and any just before a cut: the person jumped across the
 * picture) hold the pose before them; the whole-clip solve smooths nothing across a cut, stands each
 * shot on its own floor and starts it where and as the last one left off (kire_fit_camera_at). opts and info
 * may be NULL. KIRE_ERR_NO_PERSON when no frame has
 * a person, KIRE_ERR_ARG for bad options or landmarks without width,
 * height and fps, KIRE_ERR_NOMEM. */
KIRE_API kire_status kire_fit_motion(const kire_landmarks *lm, const kire_fit_opts *opts, kire_motion *out,
                            kire_fit_info *info, kire_error *err);
/* Any humanoid motion (joints named as Kire, Mixamo, CMU, Daz, Bandai
 * Namco or Unreal name them) onto Kire's skeleton with the source's
 * proportions, by positions, turned about Y to face +Z at frame 0.
 * KIRE_ERR_UNSUPPORTED when arms, legs or head cannot be named. */
KIRE_API kire_status kire_fit_retarget(const kire_motion *src, kire_motion *out, kire_error *err);

/* ======================================================================
 * Motion blocks (seed method, section 3): hand and foot trajectories cut
 * into simple motions, held as control points with frame numbers
 * ==================================================================== */

/* The four limbs that carry blocks. */
typedef enum kire_limb_kind { KIRE_LIMB_LEFT_HAND = 0, KIRE_LIMB_RIGHT_HAND, KIRE_LIMB_LEFT_FOOT, KIRE_LIMB_RIGHT_FOOT,
                              KIRE_LIMB_COUNT } kire_limb_kind;

/* "left_hand", "right_hand", "left_foot", "right_foot". */
KIRE_API extern const char *const kire_limb_names[KIRE_LIMB_COUNT];

/* A two-bone limb: root (shoulder / hip joint), mid (elbow / knee), end
 * (wrist / ankle), joint indices, -1 where not found. */
typedef struct kire_limb {
    int root, mid, end;
} kire_limb;

/* Finds the four limbs by common joint names (Kire, Mixamo "mixamorig:*",
 * CMU, Daz/Poser, Bandai Namco) or by an override string
 * "left_hand=A,B,C;right_foot=D,E,F" (joint names, root to end); *n_found
 * gets how many were found. KIRE_ERR_ARG for an override naming a
 * missing joint. */
KIRE_API kire_status kire_limbs_find(const kire_skeleton *s, const char *override_spec, kire_limb limbs[KIRE_LIMB_COUNT],
                            int *n_found, kire_error *err);

/* kire_block_opts.segmentation values. */
typedef enum kire_segmentation {
    KIRE_SEG_BEATS = 0,      /* the seed's boundaries and the motion's beats (default) */
    KIRE_SEG_SEED            /* the paper's rules alone */
} kire_segmentation;

/* Segmentation settings (README, "Motion blocks and emphasis"). Beats are
 * local minima of the limb's speed, smoothed by beat_smooth_s, of
 * prominence at least beat_prominence (m/s) and beat_relative times the
 * lower neighbouring peak, at least beat_min_s from a kept boundary. */
typedef struct kire_block_opts {
    double spacing;          /* minimum sample spacing as a fraction of the limb's length (default 0.05) */
    double still_seconds;    /* minimum still time (default 0.15 s) */
    double acute_deg;        /* angles below this are "acute" (default 90) */
    kire_segmentation segmentation;
    double beat_smooth_s;    /* default 0.05 s */
    double beat_min_s;       /* minimum block duration around a beat (default 0.2 s) */
    double beat_prominence;  /* default 0.1 m/s */
    double beat_relative;    /* default 0.25 */
} kire_block_opts;

/* Fills o with the defaults above. */
KIRE_API void kire_block_opts_default(kire_block_opts *o);

/* One limb's segmentation: control points in time order; blocks are
 * ranges [block_first, block_last] of them, consecutive blocks sharing a
 * boundary control point. Release with kire_blocks_free. */
typedef struct kire_blocks {
    int n_cp, n_blocks;
    int *cp_frame;           /* [n_cp] */
    float (*cp_pos)[3];      /* [n_cp] metres (hands: relative to the shoulder) */
    unsigned char *cp_boundary; /* [n_cp] 1 = boundary */
    int *block_first, *block_last; /* [n_blocks] control point indices */
} kire_blocks;

/* Segments a limb's trajectory traj[F][3] (metres; hands relative to their
 * shoulder) with o's rules (NULL: defaults), spacing_m absolute, frames
 * frame_time seconds apart, into out. KIRE_ERR_ARG, KIRE_ERR_NOMEM. */
KIRE_API kire_status kire_segment_limb(const float *traj, int n_frames, double frame_time, double spacing_m,
                              const kire_block_opts *o, kire_blocks *out, kire_error *err);
/* Releases b's arrays and zeroes it. */
KIRE_API void kire_blocks_free(kire_blocks *b);
/* Reconstruction (seed step 4): per-frame positions out[F][3] from each
 * block's spline through its control points at their frame numbers. */
KIRE_API void kire_blocks_reconstruct(const kire_blocks *b, int n_frames, float *out);

/* ======================================================================
 * Emphasis: kire (snap) — each block's control-point frames moved toward
 * its start, the path kept; then penetration prevention
 * ==================================================================== */

/* Body parts of the collision body (capsules on the skeleton) and the floor. */
typedef enum kire_body_part {
    KIRE_PART_HEAD = 0, KIRE_PART_NECK, KIRE_PART_CHEST, KIRE_PART_ABDOMEN, KIRE_PART_PELVIS,
    KIRE_PART_L_UPPERARM, KIRE_PART_L_FOREARM, KIRE_PART_L_HAND,
    KIRE_PART_R_UPPERARM, KIRE_PART_R_FOREARM, KIRE_PART_R_HAND,
    KIRE_PART_L_THIGH, KIRE_PART_L_SHIN, KIRE_PART_L_FOOT,
    KIRE_PART_R_THIGH, KIRE_PART_R_SHIN, KIRE_PART_R_FOOT,
    KIRE_PART_FLOOR,
    KIRE_PART_COUNT
} kire_body_part;

/* "head", ..., "floor", by kire_body_part: the keys of a --body JSON file. */
KIRE_API extern const char *const kire_body_part_names[KIRE_PART_COUNT];

/* Preset builds of the collision body. */
typedef enum kire_body_build { KIRE_BODY_AVERAGE = 0, KIRE_BODY_SLIM, KIRE_BODY_BROAD } kire_body_build;

/* The collision body's size (README, "Penetration prevention"). */
typedef struct kire_collision_opts {
    kire_body_build build;    /* radii: average (default), slim (x0.85), broad (x1.2) */
    double radius_scale;      /* times the build's radii (default 1) */
    const char *limbs;        /* limb override (kire_limbs_find), NULL = by name */
    double floor_y;           /* NaN (default): the lowest foot point of the reference motion */
    float radius_m[KIRE_PART_COUNT]; /* > 0: this part's radius in metres, instead of the build's */
} kire_collision_opts;

/* Fills o with the defaults above. */
KIRE_API void kire_collision_opts_default(kire_collision_opts *o);
/* Radii from a small JSON file {"head": 0.1, "chest": 0.12, ...} (part
 * names as kire_body_part_names, metres) into o's radius_m. KIRE_ERR_IO,
 * KIRE_ERR_FORMAT naming the bad key or value. */
KIRE_API kire_status kire_collision_opts_load(const char *path, kire_collision_opts *o, kire_error *err);

/* One stretch of frames where a limb part is in a body part (or the floor). */
typedef struct kire_penetration {
    int limb_part, body_part;     /* kire_body_part */
    int first, last;              /* frames, inclusive */
    float max_depth_m;
    int contact;                  /* 1: within allow_m, an intended contact */
} kire_penetration;

/* How penetrations are resolved. */
typedef struct kire_penetration_opts {
    double allow_m;           /* deepest contact left alone (default 0.01) */
    double clearance_m;       /* a pushed-out part ends this far off the surface (default 0.002) */
    double ease_s;            /* the correction eases in and out over this, and is gone twice this from the frames
                                 that are in (default 0.1) */
} kire_penetration_opts;

/* Fills o with the defaults above. */
KIRE_API void kire_penetration_opts_default(kire_penetration_opts *o);

/* What the penetration pass found and left. Owned arrays: part of the
 * emphasis report, released with it. */
typedef struct kire_penetration_report {
    int frames;
    int frames_in_before, frames_in_after;    /* frames with a penetration deeper than allow_m */
    double max_depth_before_m, max_depth_after_m;
    int frames_changed;                       /* frames the correction touched */
    kire_penetration *before;                 /* the stretches found, before resolution */
    int n_before;
    kire_penetration *after;                  /* what is left after it (depth > allow_m), normally none */
    int n_after;
} kire_penetration_report;

/* Emphasis settings (README, "Motion blocks and emphasis"). */
typedef struct kire_emphasis_opts {
    double strength;          /* 0 = none, 1 = default, up to 3 */
    kire_block_opts blocks;   /* segmentation settings */
    const char *limbs;        /* limb override (kire_limbs_find), NULL = by name */
    unsigned limb_mask;       /* bit per kire_limb_kind; default all four */
    double cartoon;           /* Cartoon Animation Filter amount A (0 = off) */
    double cartoon_sigma;     /* its Gaussian, seconds (default 0.05) */
    double hold;              /* stretch stops by this fraction of their length (0 = off) */
    int step;                 /* 1 = every frame, 2 = on twos, 3 = on threes */
    /* The ceiling: a re-timed block's peak speed stays at most ceiling
     * times its own input peak and at most the limb's limit; where it
     * would go faster, the block's re-timing eases toward the input until
     * it fits. 0 = no ceiling. */
    double ceiling;           /* default 2 */
    double hand_max_mps;      /* default 12 m/s (a fast punch: 8-12 m/s) */
    double foot_max_mps;      /* default 16 m/s (a martial-arts kick: 12-16 m/s) */
    /* Penetration prevention, last: hands and forearms out of the body
     * and the head, feet onto the input's floor. */
    int penetration;          /* 1 (default) or 0 */
    kire_collision_opts body;      /* the collision body (its limbs: the limbs above) */
    kire_penetration_opts pen;
} kire_emphasis_opts;

/* Fills o with the defaults above (strength 1). */
KIRE_API void kire_emphasis_opts_default(kire_emphasis_opts *o);
/* Sets o to a named preset: "none", "subtle", "default", "anime",
 * "snappy", "cartoon". KIRE_ERR_ARG naming the presets for another name. */
KIRE_API kire_status kire_emphasis_preset(const char *name, kire_emphasis_opts *o, kire_error *err);
/* The preset names, NULL-terminated. */
KIRE_API extern const char *const kire_emphasis_preset_names[];

/* One limb's segmentation and timing, as kire_emphasize made it. */
typedef struct kire_limb_report {
    int found, is_hand;
    kire_limb limb;
    double spacing_m;         /* minimum sample spacing used (m) */
    int still_frames;
    kire_blocks blocks;       /* segmentation of the (held) input */
    float *cp_new_frame;      /* [n_cp] control-point frames after emphasis */
    float *warp;              /* [F] for each output frame, the source time it shows (frames) */
    double ceiling, limit_mps; /* the ceiling in force: multiple of the input's peak, absolute m/s */
    int n_limited;            /* re-timed blocks the ceiling eased */
    int n_retimed;            /* blocks (or, for feet, airborne runs) re-timed */
} kire_limb_report;

/* What kire_emphasize did; release with kire_emphasis_report_free. */
typedef struct kire_emphasis_report {
    kire_limb_report limb[KIRE_LIMB_COUNT];
    kire_motion base;         /* the input after holds (= input when hold is 0) */
    int have_penetration;     /* the penetration pass ran */
    kire_penetration_report penetration;
} kire_emphasis_report;

/* Emphasises in (any humanoid skeleton whose limbs kire_limbs_find names)
 * into out, a new motion on in's skeleton (release with kire_motion_free).
 * rep (may be NULL) receives the segmentation and timing. opts NULL = the
 * defaults. Strength 0 with penetration off gives the input back.
 * KIRE_ERR_ARG (bad options, no limb found), KIRE_ERR_NOMEM. */
KIRE_API kire_status kire_emphasize(const kire_motion *in, const kire_emphasis_opts *opts, kire_motion *out,
                           kire_emphasis_report *rep, kire_error *err);
/* Releases rep's arrays and zeroes it. */
KIRE_API void kire_emphasis_report_free(kire_emphasis_report *rep);

/* One block's timing before and after emphasis. */
typedef struct kire_block_metrics {
    int first_frame, last_frame, n_cp;
    double peak_in, peak_out;       /* normalised time to peak speed (0..1) */
    double cover25_in, cover25_out; /* fraction of the path covered in the first 25 % of the block's time */
    double path_dev_mm;             /* max distance of the output from the input path */
} kire_block_metrics;

/* One limb's figures (README, "kire stats"). */
typedef struct kire_limb_metrics {
    int n_blocks, n_motion_blocks;  /* motion blocks: 3 or more control points */
    kire_block_metrics *block;      /* [n_blocks] */
    double median_peak_in, median_peak_out, median_cover25_in, median_cover25_out;
    double max_path_dev_mm, p95_path_dev_mm; /* output frames' distance from the input's path */
    int n_movements;                /* movements between the input's speed minima */
    double movement_peak_in, movement_peak_out; /* their median normalised time to peak speed */
    double peak_speed_in, peak_speed_out; /* fastest frame, m/s */
    int n_over_ceiling;             /* re-timed blocks whose output peak is above their ceiling */
    double reconstruction_rms_mm;   /* reconstruction (no emphasis) vs the trajectory */
} kire_limb_metrics;

/* How an emphasised motion compares with its input; release with
 * kire_emphasis_metrics_free. */
typedef struct kire_emphasis_metrics {
    kire_limb_metrics limb[KIRE_LIMB_COUNT];
    double boundary_pose_error_m;   /* max joint displacement at block boundaries */
    double bone_length_change_m;    /* max |length out - length in| over bones and frames */
    double foot_slide_in_mm, foot_slide_out_mm; /* mean horizontal foot speed in contact frames (mm/frame) */
    double max_strength_change_m;   /* max joint displacement over all frames */
} kire_emphasis_metrics;

/* Measures out (kire_emphasize's output, step 1) against rep's base into m.
 * KIRE_ERR_ARG when out does not match the report, KIRE_ERR_NOMEM. */
KIRE_API kire_status kire_emphasis_measure(const kire_emphasis_report *rep, const kire_motion *out, kire_emphasis_metrics *m,
                                  kire_error *err);
/* Releases m's arrays and zeroes it. */
KIRE_API void kire_emphasis_metrics_free(kire_emphasis_metrics *m);
/* Writes the segmentation, timing and metrics as JSON to path (atomically);
 * source names the input in the file. KIRE_ERR_EXISTS, KIRE_ERR_IO. */
KIRE_API kire_status kire_emphasis_write_stats(const char *path, int overwrite, const char *source,
                                      const kire_emphasis_opts *opts, const kire_emphasis_report *rep,
                                      const kire_emphasis_metrics *m, kire_error *err);

/* A picture of the input shown in a blocks plot at a motion frame. */
typedef struct kire_plot_thumb {
    int frame;                /* frame of the motion it shows */
    const kire_image *image;
} kire_plot_thumb;

/* Draws the seed's Fig. 3 (each limb's control points coloured by block,
 * boundaries marked, thumbnails at the right hand's block starts when
 * given) and Fig. 4 (control-point frames and speed before and after) as
 * a PNG, atomically. KIRE_ERR_UNSUPPORTED when Kire was built without
 * cairo, KIRE_ERR_EXISTS, KIRE_ERR_IO. */
KIRE_API kire_status kire_plot_blocks(const char *png_path, int overwrite, const char *title, const kire_emphasis_report *rep,
                             const kire_motion *out, const kire_plot_thumb *thumbs, int n_thumbs, kire_error *err);
/* Copies of a video's pictures at a motion's frames: frames[0..n) are
 * motion frame indices, ascending, on the timeline start_time + k *
 * frame_time (seconds, kire_fit_info.start_time); out[i] gets the first
 * picture at or after frame i (release each with kire_image_free); *got:
 * how many were found (the clip may end first). */
KIRE_API kire_status kire_video_frames_at(const char *path, double start_time, double frame_time, const int *frames, int n,
                                 kire_image *out, int *got, kire_error *err);

/* ======================================================================
 * MikuMikuDance: PMX/PMD models, VMD motions (MMD's axes: left-handed,
 * Y up, the model faces -Z; lengths in model units, about 8 cm; names
 * UTF-8 here, Shift-JIS or UTF-16 in the files)
 * ==================================================================== */

/* Longest MMD name, UTF-8 bytes with the NUL. */
#define KIRE_MMD_NAME_MAX 64

/* One link of an IK chain. */
typedef struct kire_mmd_ik_link {
    int bone;
    int has_limit;
    float lo[3], hi[3];               /* radians, per local axis */
} kire_mmd_ik_link;

/* A model's bone. */
typedef struct kire_mmd_bone {
    char name[KIRE_MMD_NAME_MAX];
    int parent;                       /* -1: none */
    float pos[3];                     /* rest position, model units, MMD axes */
    uint16_t flags;                   /* PMX bone flags (PMD: derived: 0x0020 for IK bones) */
    int ik_target;                    /* IK bones: the bone brought to this one, else -1 */
    int ik_loops;
    float ik_limit;                   /* radians per iteration */
    int n_links;
    kire_mmd_ik_link *links;          /* [n_links], from the target's parent up */
} kire_mmd_bone;

/* A model's rigid body (used to size the collision body). */
typedef struct kire_mmd_rigid {
    char name[KIRE_MMD_NAME_MAX];
    int bone;                         /* -1: none */
    int shape;                        /* 0 sphere, 1 box, 2 capsule */
    float size[3];                    /* sphere: radius; box: half extents; capsule: radius, height */
    float pos[3], rot[3];             /* model units, MMD axes; radians */
} kire_mmd_rigid;

/* An MMD model's skeleton and rigid bodies; release with kire_mmd_model_free. */
typedef struct kire_mmd_model {
    char name[128];
    int n_bones;
    kire_mmd_bone *bone;
    int n_rigid;
    kire_mmd_rigid *rigid;
} kire_mmd_model;

/* Reads a .pmx (2.0/2.1) or .pmd (1.0), by content; every count and length
 * is checked. KIRE_ERR_IO, KIRE_ERR_FORMAT. */
KIRE_API kire_status kire_mmd_model_read(const char *path, kire_mmd_model *m, kire_error *err);
/* A built-in model with MMD's standard bones (the ones Kire writes). */
KIRE_API kire_status kire_mmd_model_standard(kire_mmd_model *m, kire_error *err);
/* Releases m's arrays and zeroes it. */
KIRE_API void kire_mmd_model_free(kire_mmd_model *m);
/* Index of the bone named name (UTF-8), or -1. */
KIRE_API int kire_mmd_bone_find(const kire_mmd_model *m, const char *name);

/* A bone key: name in UTF-8 and the file's own Shift-JIS bytes. */
typedef struct kire_vmd_bone_key {
    char name[KIRE_MMD_NAME_MAX];
    uint8_t sjis[15];
    uint32_t frame;                   /* 30 fps */
    float pos[3];                     /* offset from the rest position, parent axes, model units */
    float rot[4];                     /* x, y, z, w as in the file: local rotation from the rest */
    uint8_t interp[64];               /* Bezier bytes (kire_vmd_interp_linear: straight lines) */
} kire_vmd_bone_key;

/* A morph (facial) key. */
typedef struct kire_vmd_morph_key {
    char name[KIRE_MMD_NAME_MAX];
    uint8_t sjis[15];
    uint32_t frame;
    float weight;
} kire_vmd_morph_key;

/* One IK bone's on/off state in a property key. */
typedef struct kire_vmd_ik_state {
    char name[KIRE_MMD_NAME_MAX];
    uint8_t sjis[20];
    uint8_t enabled;
} kire_vmd_ik_state;

/* A property key: the model's visibility and IK switches. */
typedef struct kire_vmd_property_key {
    uint32_t frame;
    uint8_t visible;
    int n_ik;
    kire_vmd_ik_state *ik;
} kire_vmd_property_key;

/* A VMD motion, every section; release with kire_vmd_free. */
typedef struct kire_vmd {
    uint8_t magic[30];                /* the file's header bytes, or zeros */
    char model_name[KIRE_MMD_NAME_MAX];
    uint8_t model_sjis[20];
    int n_bone_keys, n_morph_keys, n_property_keys;
    kire_vmd_bone_key *bone_keys;
    kire_vmd_morph_key *morph_keys;
    kire_vmd_property_key *property_keys;
    uint32_t n_camera, n_light, n_shadow; /* camera (61 bytes a key), light (28), self-shadow (9) */
    unsigned char *camera, *light, *shadow; /* those records, written back byte for byte */
    int n_sections;                   /* sections present after the header (2..6): older files stop early */
} kire_vmd;

/* The linear interpolation block every VMD writer uses. */
KIRE_API extern const uint8_t kire_vmd_interp_linear[64];

/* Reads a VMD (every section, old files that stop early too). KIRE_ERR_IO,
 * KIRE_ERR_FORMAT. */
KIRE_API kire_status kire_vmd_read(const char *path, kire_vmd *v, kire_error *err);
/* Writes v atomically (all six sections, or the n_sections it had).
 * KIRE_ERR_ARG for a name that Shift-JIS cannot hold, KIRE_ERR_EXISTS, KIRE_ERR_IO. */
KIRE_API kire_status kire_vmd_write(const char *path, const kire_vmd *v, int overwrite, kire_error *err);
/* Releases v's arrays and zeroes it. */
KIRE_API void kire_vmd_free(kire_vmd *v);

/* How Kire's motion is written onto an MMD model. */
typedef struct kire_mmd_export_opts {
    double scale;                     /* metres per model unit for travel and feet; 0 = from the legs' lengths */
    int fk_legs;                      /* 1: the legs as FK keys and a property key at frame 0 turning leg IK off */
} kire_mmd_export_opts;

/* Fills o with the defaults (scale from the legs, leg IK on). */
KIRE_API void kire_mmd_export_opts_default(kire_mmd_export_opts *o);

/* What kire_mmd_from_motion wrote. */
typedef struct kire_mmd_export_info {
    double scale;                     /* metres per model unit used */
    int n_frames;                     /* 30 fps frames written */
    int n_bones;                      /* bones keyed */
    int leg_ik;                       /* 1: 足ＩＫ/つま先ＩＫ keyed, 0: IK turned off */
} kire_mmd_export_info;

/* Kire's skeleton motion (the 21 KIRE_J_* joints, any frame rate) as a VMD
 * for model (NULL: the standard model) at 30 fps, into out. opts and info
 * may be NULL. KIRE_ERR_UNSUPPORTED when the model lacks standard bones. */
KIRE_API kire_status kire_mmd_from_motion(const kire_motion *m, const kire_mmd_model *model, const kire_mmd_export_opts *opts,
                                 kire_vmd *out, kire_mmd_export_info *info, kire_error *err);
/* v on model as a Kire motion at 30 fps (scale metres per model unit),
 * every bone's keys interpolated as MMD does. */
KIRE_API kire_status kire_mmd_to_motion(const kire_mmd_model *model, const kire_vmd *v, double scale, kire_motion *out,
                               kire_error *err);
/* m (kire_mmd_to_motion's motion of v on model, or one made from it) made
 * self-contained for a BVH, in place: every IK chain of the model (legs,
 * toes, hair) solved at every frame from the keyed pose as MMD's players
 * solve it (IK the VMD's property keys switch off is left off), and roots
 * after the first hung from it, their world motion kept. KIRE_ERR_NOMEM. */
KIRE_API kire_status kire_mmd_bake(const kire_mmd_model *model, const kire_vmd *v, kire_motion *m, kire_error *err);
/* Kire's emphasis on an MMD motion (README, "MikuMikuDance"): out is in's
 * bones re-keyed every frame; rep and emphasised (the motion, may be NULL)
 * as kire_emphasize's. */
KIRE_API kire_status kire_mmd_emphasize(const kire_mmd_model *model, const kire_vmd *in, const kire_emphasis_opts *opts,
                               kire_vmd *out, kire_emphasis_report *rep, kire_motion *emphasised, kire_error *err);
/* Every-frame v (on model; NULL: the standard model) turned, in place, into
 * keyframes at the motion blocks' control points with fitted Bezier curves;
 * *every gets the keys every frame took, *max_m the farthest wrist or foot
 * from the every-frame motion (metres, at scale metres per unit). */
KIRE_API kire_status kire_mmd_keyframes(const kire_mmd_model *model, const kire_emphasis_report *rep, double scale, kire_vmd *v,
                               int *every, double *max_m, kire_error *err);
/* World positions of model's bones under v at one frame (world_pos[bones][3],
 * model units, MMD axes), as the keys pose them: IK not solved (an IK bone
 * is where its keys put it; kire_mmd_bake solves the IK on a motion). */
KIRE_API kire_status kire_mmd_pose(const kire_mmd_model *model, const kire_vmd *v, uint32_t frame, float *world_pos,
                          kire_error *err);

/* ======================================================================
 * The whole pipeline in one call
 * ==================================================================== */

/* kire_convert_opts.format values. */
enum { KIRE_FORMAT_AUTO = 0, KIRE_FORMAT_BVH, KIRE_FORMAT_VMD };
/* kire_convert_opts.vmd_keys values. */
enum { KIRE_VMD_KEYS_EVERY_FRAME = 0, KIRE_VMD_KEYS_BLOCKS };

/* Everything kire_convert does, with its side outputs. */
typedef struct kire_convert_opts {
    kire_track_opts track;       /* pose model, start/end, progress (its landmarks_out as landmarks_out below) */
    kire_fit_opts fit;           /* field of view, solver, smoothing */
    const char *landmarks_out;   /* optional landmark JSON path */
    const char *overlay_out;     /* optional overlay video path (.mp4, .m4v, .mov, .mkv, .avi) */
    int overwrite;               /* outputs may replace existing regular files */
    double bvh_unit;             /* metres per BVH unit (default 0.01: centimetres) */
    int in_place;                /* keep the hips over the origin (no travel) */
    int emphasize;               /* apply kire emphasis before writing (default 0; an emphasis setting
                                    given to kire_convert_opts_set turns it on) */
    kire_emphasis_opts emphasis;
    int format;                  /* KIRE_FORMAT_AUTO (from the output's extension: .vmd, else BVH), _BVH, _VMD */
    const char *mmd_model;       /* VMD: the target model (.pmx/.pmd); NULL = the built-in standard model */
    kire_mmd_export_opts mmd;    /* VMD: scale, FK legs */
    int vmd_keys;                /* VMD: KIRE_VMD_KEYS_EVERY_FRAME (default) or _BLOCKS (keys at the
                                    control points with fitted Bezier curves) */
} kire_convert_opts;

/* Fills o with the defaults (full model with the detector's second look, whole-clip solve, emphasis 1, BVH in cm). */
KIRE_API void kire_convert_opts_default(kire_convert_opts *o);

/* A kire_convert_opts on the heap, filled with the defaults: for callers
 * that cannot lay out the struct themselves (Python ctypes, other
 * languages), with kire_convert_opts_set. Release with kire_convert_opts_free. */
KIRE_API kire_status kire_convert_opts_alloc(kire_convert_opts **out, kire_error *err);
/* Releases an options struct from kire_convert_opts_alloc (NULL is fine). */
KIRE_API void kire_convert_opts_free(kire_convert_opts *o);
/* Sets o->track.progress and progress_user (for callers that cannot reach
 * the struct's fields): fn is called every few frames; non-zero cancels. */
KIRE_API void kire_convert_opts_progress(kire_convert_opts *o, kire_progress_fn fn, void *user);

/* Applies a settings file, one JSON object of settings by name
 * ({"preset": "snappy", "strength": 1.5, "no-penetration": true}), to o,
 * as kire_convert_opts_set would in the file's order. Kire Studio writes
 * these; `kire convert --settings FILE` reads them. Settings that name
 * files (paths, limbs) are refused: they go on the command line.
 * KIRE_ERR_IO, KIRE_ERR_FORMAT naming the key, or what _set says. */
KIRE_API kire_status kire_convert_opts_load(kire_convert_opts *o, const char *path, kire_error *err);

/* Groups of settings, by the stage they belong to (kire_convert_option.group). */
enum { KIRE_OPTS_TRACK = 1, KIRE_OPTS_FIT = 2, KIRE_OPTS_OUTPUT = 4, KIRE_OPTS_MMD = 8, KIRE_OPTS_EMPHASIS = 16 };

/* One setting of kire_convert_opts by name: the CLI's options without
 * their dashes ("strength" is --strength), a settings file's keys. */
typedef struct kire_convert_option {
    const char *name;            /* "strength", "model", "no-penetration", ... */
    const char *value;           /* what its value looks like ("S", "lite|full|heavy"); NULL: a switch */
    unsigned group;              /* KIRE_OPTS_* */
    const char *help;            /* one line */
} kire_convert_option;

/* The i-th setting (0, 1, ... until NULL); static storage. */
KIRE_API const kire_convert_option *kire_convert_option_at(int i);
/* The setting named name (leading dashes ignored), or NULL. */
KIRE_API const kire_convert_option *kire_convert_option_find(const char *name);
/* Sets one setting of o from text: value is the CLI's word or number
 * ("0.7", "heavy", "1:6"), NULL (or "1") for a switch. String values
 * (paths, limbs) are kept by pointer: keep them alive while o is used.
 * Emphasis settings turn o->emphasize on. KIRE_ERR_ARG naming the setting
 * and what it takes; --body FILE.json fails as kire_collision_opts_load. */
KIRE_API kire_status kire_convert_opts_set(kire_convert_opts *o, const char *name, const char *value, kire_error *err);

/* What kire_convert did. */
typedef struct kire_convert_summary {
    kire_track_summary track;
    kire_fit_info fit;
    int out_frames;
    double fps;
    double reproj_px;            /* mean distance of the fitted skeleton's projected limb joints from the
                                    image landmarks (12 joints, frames with a person), pixels */
    double seconds;              /* wall time of the whole call */
    int format;                  /* what was written: KIRE_FORMAT_BVH or _VMD */
    kire_mmd_export_info mmd;    /* VMD: scale, frames, bones, leg IK */
    int vmd_keys;                /* VMD: bone keys written */
    int vmd_every_frame_keys;    /* VMD keyframes: the keys every frame would have taken */
    double vmd_key_error_m;      /* VMD keyframes: farthest wrist or foot from the every-frame motion (m) */
    int penetration;             /* the penetration pass ran: the figures below */
    int pen_frames_before, pen_frames_after, pen_frames_changed;
    double pen_max_before_m, pen_max_after_m;
} kire_convert_summary;

/* Video (input) -> landmarks -> fit -> emphasis -> BVH or VMD at out, with
 * the side outputs; all outputs are placed together at the end or none of
 * them. opts NULL = the defaults; sum may be NULL. Fails as
 * kire_track_video, kire_fit_motion and the writers do. */
KIRE_API kire_status kire_convert(const char *input, const char *out, const kire_convert_opts *opts,
                         kire_convert_summary *sum, kire_error *err);
/* A BVH (any humanoid skeleton) to VMD or to an emphasised BVH, as
 * kire_convert after the fit (kire_bvh_read, then kire_convert_motion). */
KIRE_API kire_status kire_convert_bvh(const char *input, const char *out, const kire_convert_opts *opts,
                             kire_convert_summary *sum, kire_error *err);
/* kire_convert's stages after the fit, on a motion fitted already
 * (kire_motion_from_video with opts' track and fit settings): in place,
 * emphasis and penetration prevention, then the BVH or VMD written to out
 * atomically: the same bytes kire_convert writes for that video and opts.
 * fitted is not changed, so one fit serves many settings (Kire Studio).
 * Any humanoid skeleton is taken; for VMD a skeleton other than Kire's is
 * retargeted onto Kire's first (kire_fit_retarget). */
KIRE_API kire_status kire_convert_motion(const kire_motion *fitted, const char *out, const kire_convert_opts *opts,
                                         kire_convert_summary *sum, kire_error *err);
/* Video to fitted motion in memory (kire_convert's first two stages): out
 * as kire_fit_motion's; info and sum may be NULL. */
KIRE_API kire_status kire_motion_from_video(const char *input, const kire_track_opts *track, const kire_fit_opts *fit,
                                   kire_motion *out, kire_fit_info *info, kire_track_summary *sum, kire_error *err);

/* ======================================================================
 * Outputs
 * ==================================================================== */

/* KIRE_OK if path could be written as an output now (its folder exists and
 * is writable; an existing file is refused unless overwrite, anything but a
 * regular file always): a check before a long job. Creates nothing. */
KIRE_API kire_status kire_output_check(const char *path, int overwrite, kire_error *err);
/* Opens a batch on the calling thread: outputs committed until the batch
 * commits are moved into place together, or none of them. Batches nest;
 * only the outermost commit moves files. */
KIRE_API void kire_output_batch_begin(void);
/* Places the batch's outputs (SIGINT and SIGTERM held off meanwhile); if one
 * cannot be placed, those already placed that were new are removed again.
 * KIRE_ERR_IO, KIRE_ERR_EXISTS. */
KIRE_API kire_status kire_output_batch_commit(kire_error *err);
/* Discards every output of the open batch. */
KIRE_API void kire_output_batch_abort(void);
/* Removes every temporary output file of the process. Async-signal-safe:
 * for a SIGINT/SIGTERM handler that then calls _exit. */
KIRE_API void kire_atomic_discard_all(void);
/* s as a JSON string, quotes included, into out[cap] (NUL-terminated, cut
 * to fit): quotes, backslashes and control bytes escaped, UTF-8 kept.
 * Returns the length the whole quoted string needs (as snprintf does): for
 * programs that write Kire's results as JSON lines, as kire batch does. */
KIRE_API size_t kire_json_quote(const char *s, char *out, size_t cap);
/* Silences FFmpeg's own log messages. It changes FFmpeg's process-wide log
 * level, so the library never calls it by itself: a command-line program
 * that prints Kire's one-line errors calls it once at start. */
KIRE_API void kire_quiet_backend_logs(void);

/* ======================================================================
 * Ground truth and scores (the benchmark's measures)
 * ==================================================================== */

/* Joints a score compares: pelvis, spine, neck, head, shoulders, elbows,
 * wrists, hips, knees, ankles (kire_score_joint_names). */
#define KIRE_SCORE_J 16

/* Names of the score's joints, in order. */
KIRE_API extern const char *const kire_score_joint_names[KIRE_SCORE_J];

/* A joint track in the camera's axes (x right, y down, z forward, metres):
 * pos[F][16][3], valid[f] = 0 where the source has no data; up and floor_h
 * give the floor when has_floor, and foot_low[F][2] then the height over
 * the floor (m) of each foot's (left, right) lowest point: its ankle, toes
 * and toe tips. Release with kire_track3d_free. */
typedef struct kire_track3d {
    int n_frames;
    double fps;
    float *pos;            /* [F][16][3] */
    unsigned char *valid;  /* [F] */
    int has_floor;
    double up[3];
    double floor_h;        /* floor height along up (m) */
    float *foot_low;       /* [F][2], with has_floor (NULL: penetration and floating are NaN) */
    float *hand_tip;       /* [F][2][3]: each hand's far end (fingertips, or the hand's End Site), in pos's
                              axes; NULL: the hand turn jitter is NaN */
} kire_track3d;

/* Releases t's arrays and zeroes it. */
KIRE_API void kire_track3d_free(kire_track3d *t);

/* Figures of a prediction against the truth (README, "Against ground truth"). */
typedef struct kire_score {
    int frames;                /* frames compared */
    double mpjpe_mm;           /* root (pelvis) aligned */
    double pa_mpjpe_mm;        /* per-frame similarity (Procrustes) aligned */
    double accel_err_mm;       /* mean |a_pred - a_true|, mm/frame^2 */
    double jitter_mm;          /* mean |jerk| of the prediction, mm/frame^3 */
    double jitter_true_mm;     /* the same for the truth */
    double foot_slide_mm;      /* mean horizontal speed of predicted ankles in true contacts, mm/frame */
    double penetration_mm;     /* depth of the predicted foot's lowest point under its floor in true contacts, mm */
    double floating_mm;        /* in true contacts, the predicted foot's lowest point's height over its planted
                                  height (the 5th percentile over the clip) beyond the true foot's, mm */
    double bone_std_mm;        /* mean over bones of the std of their length */
    double hand_peak_ratio;    /* fastest wrist speed (pelvis-relative) of the prediction over the truth's */
    double hand_turn_jitter_deg, hand_turn_jitter_true_deg; /* mean |third difference| of each hand's direction
                                  (wrist to its far end), degrees/frame^3: a hand trembling about its wrist */
    int swapped_frames;        /* frames whose arms or legs lie on the truth's other side: the elbows and wrists
                                  (knees and ankles) swapped are less than half as far off as unswapped, which are
                                  over 10 cm off */
    int twisted_frames;        /* frames of the prediction whose shoulders' left-to-right line turns more than 90
                                  degrees from the hips' about the up axis: a spine no one can twist (the truth
                                  clips' most is 54) */
} kire_score;

/* Scores pred against truth, frame k against frame k. KIRE_ERR_ARG when
 * they share too few valid frames. */
KIRE_API kire_status kire_score_tracks(const kire_track3d *pred, const kire_track3d *truth, kire_score *out, kire_error *err);
/* Reads the truth file of `kire render-demo` or the Blender renders. */
KIRE_API kire_status kire_track3d_from_truth(const char *path, kire_track3d *t, kire_error *err);
/* Reads a Kire BVH (its level camera: world X right, Y up, Z toward the camera). */
KIRE_API kire_status kire_track3d_from_bvh(const char *path, kire_track3d *t, kire_error *err);
/* Reads Kire's landmark JSON (BlazePose world landmarks, hip-centred). */
KIRE_API kire_status kire_track3d_from_landmarks(const char *path, kire_track3d *t, kire_error *err);

/* How `kire render-demo` renders. */
typedef struct kire_demo_clip_opts {
    double seconds, fps;        /* default 4 s at 30 fps */
    int width, height;          /* default 640 x 480 */
    int overwrite;
    const char *truth_json;     /* optional: camera + per-frame true joints (m) and their pixels */
    const char *truth_bvh;      /* optional: the true motion as BVH (cm) */
    double camera_angle_deg;    /* camera turned this far around the figure (0 = front; 35 = to the side) */
    const char *motion_bvh;     /* optional: play this BVH (any humanoid, retargeted) instead of the demo motion;
                                   seconds <= 0 then plays it to its end */
    double motion_start;        /* seconds into motion_bvh to start from */
} kire_demo_clip_opts;

/* Fills o with the defaults above. */
KIRE_API void kire_demo_clip_opts_default(kire_demo_clip_opts *o);
/* Renders Kire's figure (built-in motion or motion_bvh) in a room to a
 * video (and its ground truth), all outputs placed together. */
KIRE_API kire_status kire_render_demo_clip(const char *video_path, const kire_demo_clip_opts *o, kire_error *err);

#ifdef __cplusplus
}
#endif
#endif
