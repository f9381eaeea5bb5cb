#!/usr/bin/env python3
"""OpenCV beside robotx-vision on the same frame (crates/vision/README.md).

Run `cargo bench -p robotx-vision --bench colour --bench mser` first: it renders the frame, writes it to
$TMPDIR/robotx_vision_bench_frame.png and our HSV of it to robotx_vision_bench_frame.hsv.
This times OpenCV (PyPI opencv-python-headless) on it: cvtColor RGB->HSV of the whole frame,
and of the first gate's red buoy's search window (66 x 51 px at x 831, y 161) with an inRange
mask and a mean, as the colour step does; and compares our HSV with OpenCV's, pixel by pixel.
"""
import os, statistics, sys, tempfile, time
import cv2
import numpy as np

tmp = tempfile.gettempdir()
png = os.path.join(tmp, "robotx_vision_bench_frame.png")
bgr = cv2.imread(png, cv2.IMREAD_COLOR)
if bgr is None:
    sys.exit(f"no frame at {png}: run cargo bench -p robotx-vision --bench colour first")
rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
cv2.setNumThreads(1)


def timeit(fn, n=200):
    fn()
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts) * 1e3


print(f"opencv {cv2.__version__}, numpy {np.__version__}, one thread")
print(f"cvtColor RGB2HSV 1280x720: {timeit(lambda: cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)):.3f} ms")
win = rgb[161:212, 831:897]


def window():
    h = cv2.cvtColor(win, cv2.COLOR_RGB2HSV)
    m = cv2.inRange(h, (170, 90, 40), (180, 255, 255)) | cv2.inRange(h, (0, 90, 40), (3, 255, 255))
    return cv2.mean(h, mask=m)


print(f"search window 66x51: cvtColor + 2 inRange + masked mean: {timeit(window, 2000) * 1e3:.1f} us")
ours = os.path.join(tmp, "robotx_vision_bench_frame.hsv")
if os.path.exists(ours):
    a = np.fromfile(ours, dtype=np.uint8).reshape(rgb.shape)
    b = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
    diff = np.abs(a.astype(int) - b.astype(int))
    print(f"our HSV vs OpenCV's: {int((diff.max(axis=2) > 0).sum())} of {a.shape[0] * a.shape[1]} pixels differ, max {int(diff.max())}")

grey_path = os.path.join(tmp, "robotx_vision_bench_dock.grey")
if os.path.exists(grey_path):
    grey = np.fromfile(grey_path, dtype=np.uint8).reshape(720, 1280)
    mser = cv2.MSER_create(5, 30, 200000, 0.25)
    regions, _ = mser.detectRegions(grey)
    t = timeit(lambda: mser.detectRegions(grey), 20)
    print(f"MSER (delta 5, area 30..200000, variation 0.25), both polarities, the dock from 20 m: {len(regions)} regions in {t:.1f} ms")
    half = cv2.resize(grey, (640, 360), interpolation=cv2.INTER_AREA)
    mser_half = cv2.MSER_create(8, 24, 20000, 0.3)
    regions, _ = mser_half.detectRegions(half)
    t = timeit(lambda: mser_half.detectRegions(half), 50)
    print(f"MSER as the placard detector runs it (half resolution 640x360, delta 8, area 24..20000, variation 0.3), both polarities: {len(regions)} regions in {t:.1f} ms")
