/*
 * video_write.c — encoding RGB frames to a video file with FFmpeg's
 * libraries (H.264 via libx264 when present, else MPEG-4), through a
 * temporary file renamed into place on success.
 */
#include "kire/io.h"
#include "kire/video.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>

struct kire_video_writer {
    AVFormatContext *fmt;
    AVCodecContext *enc;
    AVStream *st;
    AVFrame *frame;
    AVPacket *pkt;
    struct SwsContext *sws;
    int in_w, in_h;
    int64_t next_pts;
    kire_atomic_file af;
};

static void writer_free(kire_video_writer *w)
{
    if (!w) return;
    if (w->fmt && w->fmt->pb) avio_closep(&w->fmt->pb);
    avformat_free_context(w->fmt);
    avcodec_free_context(&w->enc);
    av_frame_free(&w->frame);
    av_packet_free(&w->pkt);
    sws_freeContext(w->sws);
    free(w);
}

kire_status kire_video_writer_check(const char *path, kire_error *err)
{
    static const char *const ext[] = {".mp4", ".m4v", ".mov", ".mkv", ".avi"};
    size_t n = strlen(path);
    for (size_t i = 0; i < sizeof ext / sizeof ext[0]; i++)
        if (n > strlen(ext[i]) && !strcasecmp(path + n - strlen(ext[i]), ext[i])) return KIRE_OK;
    return kire_error_set(err, KIRE_ERR_ARG, "%s: Kire writes video as .mp4, .mov, .mkv or .avi; give the file one of those names", path);
}

kire_status kire_video_writer_open(const char *path, int width, int height, double fps, int overwrite,
                                   kire_video_writer **out, kire_error *err)
{
    *out = NULL;
    if (width < 2 || height < 2 || width > 16384 || height > 16384 || !(fps > 0 && fps < 1000))
        return kire_error_set(err, KIRE_ERR_ARG, "cannot encode %dx%d video at %g fps", width, height, fps);
    kire_status st = kire_video_writer_check(path, err);
    if (st) return st;
    kire_video_writer *w = calloc(1, sizeof *w);
    if (!w) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    st = kire_atomic_open(&w->af, path, overwrite, err);
    if (st) {
        free(w);
        return st;
    }
    /* FFmpeg writes through its own I/O; keep only the temporary's name. */
    fclose(w->af.f);
    w->af.f = NULL;
    if (avformat_alloc_output_context2(&w->fmt, NULL, NULL, path) < 0 || !w->fmt) {
        st = kire_error_set(err, KIRE_ERR_ARG, "%s: unknown video format; use a name ending in .mp4, .mkv, .mov or .avi", path);
        goto fail;
    }
    const AVCodec *codec = avcodec_find_encoder_by_name("libx264");
    if (!codec) codec = avcodec_find_encoder(AV_CODEC_ID_MPEG4);
    if (!codec) {
        st = kire_error_set(err, KIRE_ERR_BACKEND, "FFmpeg has no H.264 or MPEG-4 encoder");
        goto fail;
    }
    w->st = avformat_new_stream(w->fmt, NULL);
    w->enc = avcodec_alloc_context3(codec);
    w->frame = av_frame_alloc();
    w->pkt = av_packet_alloc();
    if (!w->st || !w->enc || !w->frame || !w->pkt) {
        st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
        goto fail;
    }
    w->in_w = width;
    w->in_h = height;
    w->enc->width = width & ~1;
    w->enc->height = height & ~1;
    w->enc->pix_fmt = AV_PIX_FMT_YUV420P;
    AVRational fr = av_d2q(fps, 100000);
    w->enc->time_base = av_inv_q(fr);
    w->enc->framerate = fr;
    w->enc->gop_size = 30;
    w->enc->thread_count = 2;
    if (w->fmt->oformat->flags & AVFMT_GLOBALHEADER) w->enc->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    AVDictionary *o = NULL;
    if (!strcmp(codec->name, "libx264")) {
        av_dict_set(&o, "preset", "veryfast", 0);
        av_dict_set(&o, "crf", "18", 0);
    } else {
        w->enc->bit_rate = 8000000;
    }
    int ret = avcodec_open2(w->enc, codec, &o);
    av_dict_free(&o);
    if (ret < 0) {
        st = kire_error_set(err, KIRE_ERR_BACKEND, "cannot open the %s encoder", codec->name);
        goto fail;
    }
    avcodec_parameters_from_context(w->st->codecpar, w->enc);
    w->st->time_base = w->enc->time_base;
    if (avio_open(&w->fmt->pb, w->af.tmp, AVIO_FLAG_WRITE) < 0) {
        st = kire_error_set(err, KIRE_ERR_IO, "cannot write %s", path);
        goto fail;
    }
    if (avformat_write_header(w->fmt, NULL) < 0) {
        st = kire_error_set(err, KIRE_ERR_BACKEND, "cannot start writing %s", path);
        goto fail;
    }
    w->frame->format = w->enc->pix_fmt;
    w->frame->width = w->enc->width;
    w->frame->height = w->enc->height;
    if (av_frame_get_buffer(w->frame, 0) < 0) {
        st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
        goto fail;
    }
    w->sws = sws_getContext(width, height, AV_PIX_FMT_RGB24, w->enc->width, w->enc->height, AV_PIX_FMT_YUV420P,
                            SWS_BILINEAR, NULL, NULL, NULL);
    if (!w->sws) {
        st = kire_error_set(err, KIRE_ERR_BACKEND, "cannot set up colour conversion");
        goto fail;
    }
    *out = w;
    return KIRE_OK;
fail:
    kire_atomic_abort(&w->af);
    writer_free(w);
    return st;
}

static int drain(kire_video_writer *w)
{
    for (;;) {
        int ret = avcodec_receive_packet(w->enc, w->pkt);
        if (ret == AVERROR(EAGAIN) || ret == AVERROR_EOF) return 0;
        if (ret < 0) return ret;
        av_packet_rescale_ts(w->pkt, w->enc->time_base, w->st->time_base);
        w->pkt->stream_index = w->st->index;
        ret = av_interleaved_write_frame(w->fmt, w->pkt);
        if (ret < 0) return ret;
    }
}

kire_status kire_video_writer_frame(kire_video_writer *w, const kire_image *rgb, kire_error *err)
{
    if (rgb->width != w->in_w || rgb->height != w->in_h)
        return kire_error_set(err, KIRE_ERR_ARG, "frame size %dx%d differs from the video's %dx%d", rgb->width,
                              rgb->height, w->in_w, w->in_h);
    if (av_frame_make_writable(w->frame) < 0) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    const uint8_t *src[4] = {rgb->data, NULL, NULL, NULL};
    int sstride[4] = {rgb->stride, 0, 0, 0};
    sws_scale(w->sws, src, sstride, 0, rgb->height, w->frame->data, w->frame->linesize);
    w->frame->pts = w->next_pts++;
    if (avcodec_send_frame(w->enc, w->frame) < 0 || drain(w) < 0)
        return kire_error_set(err, KIRE_ERR_IO, "cannot encode video (disk full?)");
    return KIRE_OK;
}

kire_status kire_video_writer_close(kire_video_writer *w, kire_error *err)
{
    kire_status st = KIRE_OK;
    if (avcodec_send_frame(w->enc, NULL) < 0 || drain(w) < 0 || av_write_trailer(w->fmt) < 0)
        st = kire_error_set(err, KIRE_ERR_IO, "cannot finish %s (disk full?)", w->af.path);
    if (w->fmt->pb) avio_closep(&w->fmt->pb);
    if (st) kire_atomic_abort(&w->af);
    else st = kire_atomic_commit(&w->af, err); /* FFmpeg closed the temporary: this moves it into place */
    writer_free(w);
    return st;
}

void kire_video_writer_abort(kire_video_writer *w)
{
    if (!w) return;
    if (w->fmt && w->fmt->pb) avio_closep(&w->fmt->pb);
    kire_atomic_abort(&w->af);
    writer_free(w);
}
