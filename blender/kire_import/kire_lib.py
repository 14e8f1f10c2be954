# kire_lib.py — Kire for the add-on: libkire.so through ctypes (kire.h's
# kire_convert with settings by name and a progress callback), or the `kire`
# program when the library cannot be loaded. No Blender imports here.

import ctypes
import ctypes.util
import os
import re
import shutil
import subprocess

HERE = os.path.dirname(os.path.abspath(__file__))


class _Error(ctypes.Structure):
    _fields_ = [("code", ctypes.c_int), ("msg", ctypes.c_char * 512)]


class _Progress(ctypes.Structure):
    _fields_ = [("stage", ctypes.c_char_p), ("frame", ctypes.c_int64), ("total", ctypes.c_int64),
                ("elapsed", ctypes.c_double), ("media_time", ctypes.c_double)]


_PROGRESS_FN = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(_Progress))
_lib = None
_lib_tried = False


def _candidates():
    """$KIRE_LIBRARY, a copy inside the add-on, then the system's."""
    env = os.environ.get("KIRE_LIBRARY")
    if env:
        return [env]  # named explicitly: that one or none
    found = ctypes.util.find_library("kire")
    return [os.path.join(HERE, "lib", "libkire.so")] + ([found] if found else []) + \
        ["/usr/local/lib/libkire.so", "/usr/lib/libkire.so"]


def library():
    """libkire loaded through ctypes, or None."""
    global _lib, _lib_tried
    if _lib_tried:
        return _lib
    _lib_tried = True
    for path in _candidates():
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        lib.kire_version.restype = ctypes.c_char_p
        lib.kire_convert_opts_alloc.argtypes = [ctypes.POINTER(ctypes.c_void_p), ctypes.POINTER(_Error)]
        lib.kire_convert_opts_set.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_char_p, ctypes.POINTER(_Error)]
        lib.kire_convert_opts_free.argtypes = [ctypes.c_void_p]
        lib.kire_convert_opts_progress.argtypes = [ctypes.c_void_p, _PROGRESS_FN, ctypes.c_void_p]
        lib.kire_convert.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.POINTER(_Error)]
        _lib = lib
        break
    return _lib


def program():
    """The `kire` program: $KIRE_BIN, else on PATH, or None."""
    return os.environ.get("KIRE_BIN") or shutil.which("kire")


def backend_name():
    lib = library()
    if lib:
        return "libkire %s" % lib.kire_version().decode()
    return "the kire program" if program() else "no Kire found (install kire, or set KIRE_LIBRARY)"


class Job:
    """One conversion, video -> BVH; run() may go on a worker thread (ctypes
    releases the GIL during kire_convert); cancel = True stops it."""

    def __init__(self, video, bvh, settings):
        self.video, self.bvh, self.settings = video, bvh, settings
        self.frame, self.total, self.error, self.cancel = 0, 0, None, False
        self.used = None

    def percent(self):
        return 100.0 * self.frame / self.total if self.total else 0.0

    def status(self):
        return "%d / %d frames" % (self.frame, self.total) if self.total else "%d frames" % self.frame

    def summary(self):
        return "%d frames tracked with %s" % (self.frame, self.used)

    def run(self):
        try:
            if library():
                self._run_library(library())
            elif program():
                self._run_program(program())
            else:
                self.error = "neither libkire nor the kire program was found: install Kire, or set KIRE_LIBRARY or KIRE_BIN"
        except Exception as e:  # reported in Blender, never a traceback in the user's face
            self.error = str(e)

    def _run_library(self, lib):
        self.used = "libkire " + lib.kire_version().decode()
        err = _Error()
        opts = ctypes.c_void_p()
        if lib.kire_convert_opts_alloc(ctypes.byref(opts), ctypes.byref(err)):
            self.error = err.msg.decode(errors="replace")
            return
        keep = []  # string values are kept by pointer: alive until kire_convert returns
        try:
            for name, value in self.settings:
                v = None if value is None else value.encode()
                keep.append(v)
                if lib.kire_convert_opts_set(opts, name.encode(), v, ctypes.byref(err)):
                    self.error = err.msg.decode(errors="replace")
                    return

            @_PROGRESS_FN
            def progress(user, p):
                self.frame, self.total = p.contents.frame, p.contents.total
                return 1 if self.cancel else 0
            lib.kire_convert_opts_progress(opts, progress, None)
            if lib.kire_convert(self.video.encode(), self.bvh.encode(), opts, None, ctypes.byref(err)):
                self.error = err.msg.decode(errors="replace")
        finally:
            lib.kire_convert_opts_free(opts)

    def _run_program(self, exe):
        self.used = exe
        args = [exe, "convert", self.video, "-o", self.bvh, "--force", "-q"]
        for name, value in self.settings:
            args += ["--" + name] + ([] if value is None else [value])
        proc = subprocess.Popen(args, stderr=subprocess.PIPE, text=True)
        while proc.poll() is None:
            if self.cancel:
                proc.terminate()  # Kire removes its temporary output on SIGTERM
            try:
                proc.wait(timeout=0.2)
            except subprocess.TimeoutExpired:
                pass
        msg = proc.stderr.read().strip()
        if proc.returncode:
            self.error = re.sub(r"^kire: ", "", msg.splitlines()[-1] if msg else "kire exited with %d" % proc.returncode)
