#!/usr/bin/env python3
"""ctypes_test.py — libkire.so from Python's ctypes, as the Blender add-on
loads it: version, settings by name, a conversion equal to the CLI's, a
bad input's status and message, and a cancel from the progress callback.
Usage: ctypes_test.py LIBKIRE.so VIDEO CLI_BVH_AT_STRENGTH_1.5 OUTDIR"""
import ctypes, os, sys

lib_path, video, expect_bvh, outdir = sys.argv[1:5]
lib = ctypes.CDLL(lib_path)

class Error(ctypes.Structure):
    _fields_ = [("code", ctypes.c_int), ("msg", ctypes.c_char * 512)]

class Progress(ctypes.Structure):
    _fields_ = [("stage", ctypes.c_char_p), ("frame", ctypes.c_int64), ("total", ctypes.c_int64),
                ("elapsed", ctypes.c_double), ("media_time", ctypes.c_double)]

PROGRESS_FN = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(Progress))
lib.kire_version.restype = ctypes.c_char_p
lib.kire_convert_opts_alloc.argtypes = [ctypes.POINTER(ctypes.c_void_p), ctypes.POINTER(Error)]
lib.kire_convert_opts_set.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_char_p, ctypes.POINTER(Error)]
lib.kire_convert_opts_free.argtypes = [ctypes.c_void_p]
lib.kire_convert.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.POINTER(Error)]
lib.kire_convert_opts_progress.argtypes = [ctypes.c_void_p, PROGRESS_FN, ctypes.c_void_p]

failures = []
def check(what, ok):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok: failures.append(what)

check("kire_version() is 0.x: %s" % lib.kire_version().decode(), lib.kire_version().startswith(b"0."))
err = Error()
opts = ctypes.c_void_p()
check("kire_convert_opts_alloc", lib.kire_convert_opts_alloc(ctypes.byref(opts), ctypes.byref(err)) == 0)
check("strength 1.5 accepted", lib.kire_convert_opts_set(opts, b"strength", b"1.5", ctypes.byref(err)) == 0)
check("strength 9 refused, naming the range",
      lib.kire_convert_opts_set(opts, b"strength", b"9", ctypes.byref(err)) == 1 and b"between 0 and 3" in err.msg)

calls = []
@PROGRESS_FN
def progress(user, p):
    calls.append(p.contents.frame)
    return 0
lib.kire_convert_opts_progress(opts, progress, None)
out = os.path.join(outdir, "ctypes.bvh").encode()
st = lib.kire_convert(video.encode(), out, opts, None, ctypes.byref(err))
check("kire_convert through ctypes: status %d %s" % (st, err.msg.decode()), st == 0)
check("progress reported %d times, frames increasing" % len(calls), len(calls) > 0 and calls == sorted(calls))
check("the BVH equals kire convert --strength 1.5", open(out, "rb").read() == open(expect_bvh, "rb").read())

st = lib.kire_convert(b"/nonexistent/clip.mp4", os.path.join(outdir, "x.bvh").encode(), opts, None, ctypes.byref(err))
check("a missing video: KIRE_ERR_IO (3) and a message naming it", st == 3 and b"/nonexistent/clip.mp4" in err.msg)

@PROGRESS_FN
def cancel(user, p):
    return 1
lib.kire_convert_opts_progress(opts, cancel, None)
cancelled = os.path.join(outdir, "cancelled.bvh")
st = lib.kire_convert(video.encode(), cancelled.encode(), opts, None, ctypes.byref(err))
check("cancel from the callback: KIRE_ERR_INTERRUPTED, nothing written", st == 8 and not os.path.exists(cancelled))
lib.kire_convert_opts_free(opts)
print("ctypes: %d failed" % len(failures))
sys.exit(1 if failures else 0)
