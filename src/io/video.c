/*
 * video.c — video and image input through libavformat/libavcodec/libswscale.
 * Frames are decoded one at a time (memory does not grow with length),
 * converted to RGB24 with the stream's colour matrix and range, rotated by
 * the display matrix, and stamped with their presentation time.
 */
#include "kire/video.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/display.h>
#include <libavutil/imgutils.h>
#include <libavutil/log.h>
#include <libswscale/swscale.h>

struct kire_video {
    AVFormatContext *fmt;
    AVCodecContext *dec;
    AVPacket *pkt;
    AVFrame *frame;
    struct SwsContext *sws;
    int stream;
    int sws_w, sws_h, sws_fmt;
    kire_image rgb, rotated;
    kire_video_info info;
    int eof_sent, done;
    double seek_to;           /* drop frames before this time */
    int64_t start_pts;
    AVRational tb;
    char path[1024];
};

static kire_status av_fail(kire_error *err, kire_status code, const char *what, const char *path, int ret)
{
    char buf[128];
    av_strerror(ret, buf, sizeof buf);
    return kire_error_set(err, code, "%s %s: %s", what, path, buf);
}

void kire_video_close(kire_video *v)
{
    if (!v) return;
    sws_freeContext(v->sws);
    av_frame_free(&v->frame);
    av_packet_free(&v->pkt);
    avcodec_free_context(&v->dec);
    avformat_close_input(&v->fmt);
    kire_image_free(&v->rgb);
    kire_image_free(&v->rotated);
    free(v);
}

const kire_video_info *kire_video_get_info(const kire_video *v) { return &v->info; }

kire_status kire_video_open(const char *path, kire_video **out, kire_error *err)
{
    *out = NULL;
    struct stat sb;
    if (stat(path, &sb) != 0)
        return kire_error_set(err, KIRE_ERR_IO, "cannot open %s: %s (check the path)", path, strerror(errno));
    if (S_ISDIR(sb.st_mode))
        return kire_error_set(err, KIRE_ERR_IO, "%s is a folder, not a video file (give the path of a video)", path);
    if (sb.st_size == 0)
        return kire_error_set(err, KIRE_ERR_FORMAT, "%s is empty (0 bytes): give a video or image file", path);
    kire_video *v = calloc(1, sizeof *v);
    if (!v) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    snprintf(v->path, sizeof v->path, "%s", path);
    kire_status st = KIRE_OK;
    int ret = avformat_open_input(&v->fmt, path, NULL, NULL);
    if (ret < 0) {
        st = ret == AVERROR(EACCES) ? av_fail(err, KIRE_ERR_IO, "cannot read", path, ret)
                                    : kire_error_set(err, KIRE_ERR_FORMAT,
                                                     "%s is not a video or image Kire can read (try an mp4, mov, webm, avi, jpg or png)", path);
        goto fail;
    }
    if ((ret = avformat_find_stream_info(v->fmt, NULL)) < 0) {
        st = kire_error_set(err, KIRE_ERR_FORMAT, "%s: cannot read the stream layout; the file may be damaged or truncated", path);
        goto fail;
    }
    const AVCodec *codec = NULL;
    v->stream = av_find_best_stream(v->fmt, AVMEDIA_TYPE_VIDEO, -1, -1, &codec, 0);
    if (v->stream < 0 || !codec) {
        st = kire_error_set(err, KIRE_ERR_FORMAT,
                            v->stream == AVERROR_DECODER_NOT_FOUND ? "%s: no decoder for its video codec"
                                                                     : "%s has no video stream (is it audio only?): give a video of a person",
                            path);
        goto fail;
    }
    AVStream *s = v->fmt->streams[v->stream];
    v->dec = avcodec_alloc_context3(codec);
    if (!v->dec || avcodec_parameters_to_context(v->dec, s->codecpar) < 0) {
        st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory opening %s", path);
        goto fail;
    }
    v->dec->thread_count = 2;
    if ((ret = avcodec_open2(v->dec, codec, NULL)) < 0) {
        st = av_fail(err, KIRE_ERR_FORMAT, "cannot open the video decoder for", path, ret);
        goto fail;
    }
    v->pkt = av_packet_alloc();
    v->frame = av_frame_alloc();
    if (!v->pkt || !v->frame) {
        st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
        goto fail;
    }
    v->tb = s->time_base;
    v->start_pts = s->start_time != AV_NOPTS_VALUE ? s->start_time : 0;
    v->seek_to = -1;
    /* Rotation from the display matrix: av_display_rotation_get is counter-clockwise. */
    const uint8_t *dm = av_stream_get_side_data(s, AV_PKT_DATA_DISPLAYMATRIX, NULL);
    int rot = 0;
    if (dm) {
        double a = -av_display_rotation_get((const int32_t *)dm);
        if (!isnan(a)) {
            rot = (int)lrint(a / 90.0) * 90;
            rot = ((rot % 360) + 360) % 360;
        }
    }
    kire_video_info *in = &v->info;
    in->rotation = rot;
    int w = s->codecpar->width, h = s->codecpar->height;
    if (w <= 0 || h <= 0 || w > 16384 || h > 16384) {
        st = kire_error_set(err, KIRE_ERR_FORMAT, "%s: video size %dx%d is invalid", path, w, h);
        goto fail;
    }
    in->width = (rot == 90 || rot == 270) ? h : w;
    in->height = (rot == 90 || rot == 270) ? w : h;
    /* The nominal rate: r_frame_rate when it agrees with the average (avg_frame_rate of
     * a short mp4 is skewed by the last frame's missing duration: 60 frames -> 30.5 fps). */
    double avg = s->avg_frame_rate.num > 0 && s->avg_frame_rate.den > 0 ? av_q2d(s->avg_frame_rate) : 0;
    double rfr = s->r_frame_rate.num > 0 && s->r_frame_rate.den > 0 ? av_q2d(s->r_frame_rate) : 0;
    in->fps = (rfr > 0 && rfr <= 240 && (avg <= 0 || fabs(avg - rfr) < 0.1 * rfr)) ? rfr : avg;
    if (s->duration != AV_NOPTS_VALUE) in->duration = s->duration * av_q2d(s->time_base);
    else if (v->fmt->duration != AV_NOPTS_VALUE) in->duration = v->fmt->duration / (double)AV_TIME_BASE;
    in->frame_estimate = s->nb_frames > 0 ? s->nb_frames : (int64_t)(in->duration * in->fps + 0.5);
    const char *fname = v->fmt->iformat ? v->fmt->iformat->name : "";
    in->is_image = strstr(fname, "image2") || strstr(fname, "_pipe") || in->frame_estimate == 1;
    if (in->is_image) in->frame_estimate = 1;
    snprintf(in->codec, sizeof in->codec, "%s", codec->name);
    snprintf(in->container, sizeof in->container, "%s", fname);
    *out = v;
    return KIRE_OK;
fail:
    kire_video_close(v);
    return st;
}

static kire_status convert(kire_video *v, kire_error *err)
{
    AVFrame *f = v->frame;
    if (f->width <= 0 || f->height <= 0 || f->width > 16384 || f->height > 16384)
        return kire_error_set(err, KIRE_ERR_FORMAT, "%s: decoded a frame with a bad size", v->path);
    if (!v->sws || v->sws_w != f->width || v->sws_h != f->height || v->sws_fmt != f->format) {
        sws_freeContext(v->sws);
        v->sws = sws_getContext(f->width, f->height, (enum AVPixelFormat)f->format, f->width, f->height,
                                AV_PIX_FMT_RGB24, SWS_BILINEAR | SWS_ACCURATE_RND | SWS_FULL_CHR_H_INT, NULL, NULL, NULL);
        if (!v->sws) return kire_error_set(err, KIRE_ERR_BACKEND, "%s: cannot convert pixel format", v->path);
        int cs = f->colorspace != AVCOL_SPC_UNSPECIFIED ? (int)f->colorspace
                 : (f->height >= 720 ? SWS_CS_ITU709 : SWS_CS_ITU601);
        int full = f->color_range == AVCOL_RANGE_JPEG || f->format == AV_PIX_FMT_YUVJ420P ||
                   f->format == AV_PIX_FMT_YUVJ422P || f->format == AV_PIX_FMT_YUVJ444P;
        const int *coef = sws_getCoefficients(cs);
        sws_setColorspaceDetails(v->sws, coef, full, sws_getCoefficients(SWS_CS_DEFAULT), 1, 0, 1 << 16, 1 << 16);
        v->sws_w = f->width;
        v->sws_h = f->height;
        v->sws_fmt = f->format;
        kire_image_free(&v->rgb);
        kire_status st = kire_image_alloc(&v->rgb, f->width, f->height, err);
        if (st) return st;
    }
    uint8_t *dst[4] = {v->rgb.data, NULL, NULL, NULL};
    int dst_stride[4] = {v->rgb.stride, 0, 0, 0};
    sws_scale(v->sws, (const uint8_t *const *)f->data, f->linesize, 0, f->height, dst, dst_stride);
    if (v->info.rotation) {
        kire_image_free(&v->rotated);
        return kire_image_rotate(&v->rgb, v->info.rotation, &v->rotated, err);
    }
    return KIRE_OK;
}

kire_status kire_video_next(kire_video *v, const kire_image **frame, double *t, int *got, kire_error *err)
{
    *got = 0;
    while (!v->done) {
        int ret = avcodec_receive_frame(v->dec, v->frame);
        if (ret == 0) {
            int64_t pts = v->frame->best_effort_timestamp;
            if (pts == AV_NOPTS_VALUE) pts = v->frame->pts;
            double ft = pts == AV_NOPTS_VALUE ? 0.0 : (pts - v->start_pts) * av_q2d(v->tb);
            if (v->seek_to >= 0 && ft + 1e-6 < v->seek_to) {
                av_frame_unref(v->frame);
                continue;
            }
            v->seek_to = -1;
            kire_status st = convert(v, err);
            av_frame_unref(v->frame);
            if (st) return st;
            *frame = v->info.rotation ? &v->rotated : &v->rgb;
            *t = ft;
            *got = 1;
            return KIRE_OK;
        }
        if (ret == AVERROR_EOF) {
            v->done = 1;
            break;
        }
        if (ret != AVERROR(EAGAIN)) return av_fail(err, KIRE_ERR_FORMAT, "cannot decode", v->path, ret);
        if (v->eof_sent) {
            v->done = 1;
            break;
        }
        ret = av_read_frame(v->fmt, v->pkt);
        if (ret < 0) {
            /* End of file, or a truncated file: flush what was decoded. */
            avcodec_send_packet(v->dec, NULL);
            v->eof_sent = 1;
            continue;
        }
        if (v->pkt->stream_index == v->stream) {
            ret = avcodec_send_packet(v->dec, v->pkt);
            /* A damaged packet is skipped (the decoder conceals it); keep reading. */
            (void)ret;
        }
        av_packet_unref(v->pkt);
    }
    return KIRE_OK;
}

kire_status kire_video_seek(kire_video *v, double t, kire_error *err)
{
    if (t <= 0) return KIRE_OK;
    int64_t ts = v->start_pts + (int64_t)(t / av_q2d(v->tb));
    if (av_seek_frame(v->fmt, v->stream, ts, AVSEEK_FLAG_BACKWARD) < 0) {
        /* Not seekable: decode from here and drop frames. */
        v->seek_to = t;
        return KIRE_OK;
    }
    avcodec_flush_buffers(v->dec);
    v->eof_sent = v->done = 0;
    v->seek_to = t;
    (void)err;
    return KIRE_OK;
}

kire_status kire_video_frames_at(const char *path, double start_time, double frame_time, const int *frames, int n,
                                 kire_image *out, int *got, kire_error *err)
{
    *got = 0;
    kire_video *v;
    kire_status st = kire_video_open(path, &v, err);
    if (st) return st;
    while (*got < n) {
        const kire_image *fr;
        double t;
        int have;
        if ((st = kire_video_next(v, &fr, &t, &have, err)) || !have) break;
        if (lround((t - start_time) / frame_time) < frames[*got]) continue;
        kire_image *im = &out[*got];
        if ((st = kire_image_alloc(im, fr->width, fr->height, err))) break;
        for (int r = 0; r < fr->height; r++)
            memcpy(im->data + (size_t)r * im->stride, fr->data + (size_t)r * fr->stride, (size_t)fr->width * 3);
        (*got)++;
    }
    kire_video_close(v);
    return st;
}

void kire_quiet_backend_logs(void) { av_log_set_level(AV_LOG_QUIET); }
