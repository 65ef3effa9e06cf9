#!/usr/bin/env python3
"""Rewrites a folder of binary mask PNGs the way segmenters and notebooks save masks, with
Pillow (the library users write them with): `python3 pillow_masks.py SRC DST KIND`.

KIND: jpeg (quality 85, grey), soft (8-bit grey, a Gaussian blur of 2 px: a probability map),
rgba (white island on a transparent black sea, alpha 255 on the island only), palette (P mode,
island index 1), gray16 (16-bit grey, 65535 on the island), ids (8-bit instance ids: the island
1, nothing else).
"""
import pathlib
import sys

from PIL import Image, ImageFilter

src, dst, kind = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2]), sys.argv[3]
dst.mkdir(parents=True, exist_ok=True)
for f in sorted(src.glob("*.png")):
    island = Image.open(f).convert("L").point(lambda v: 255 if v else 0)
    if kind == "jpeg":
        island.save(dst / (f.stem + ".jpg"), quality=85)
    elif kind == "soft":
        island.filter(ImageFilter.GaussianBlur(2)).save(dst / f.name)
    elif kind == "rgba":
        rgba = Image.merge("RGBA", (island, island, island, island))
        rgba.save(dst / f.name)
    elif kind == "palette":
        p = island.point(lambda v: 1 if v else 0).convert("P")
        p.putpalette([0, 0, 0, 255, 255, 255] + [0] * 762)
        p.save(dst / f.name)
    elif kind == "gray16":
        island.point(lambda v: 65535 if v else 0, mode="I").convert("I;16").save(dst / f.name)
    elif kind == "ids":
        island.point(lambda v: 1 if v else 0).save(dst / f.name)
    else:
        sys.exit(f"unknown kind {kind}")
print(len(list(dst.iterdir())))
