#!/usr/bin/env python3
"""Rewrites a folder of binary mask PNGs as instance masks, the way SAM's and SAM 2's automatic
mask generators and instance-segmentation tools write them, with the real libraries (pycocotools
for COCO run-length encoding, Pillow for id images): `python3 instance_masks.py SRC DST KIND`.

Every frame gets several instances: the island (the binary mask), the sea (its complement), a
"neighbour" block in the frame's left tenth that the island mask leaves as sea, and, in the COCO
kinds, a "house" nested inside the island (SAM's whole/part/sub-part masks).

KIND: coco-frames (one JSON list of annotations per frame, SAM's `amg.py` output), coco-results
(one JSON for all frames: COCO results with image_id), coco-dataset (one JSON with images and
annotations), ids (16-bit instance-id PNG: sea 0, neighbour 3, island 9).
"""
import json
import pathlib
import sys

import numpy as np
import pycocotools.mask as coco
from PIL import Image

src, dst, kind = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2]), sys.argv[3]
dst.mkdir(parents=True, exist_ok=True)


def rle(mask):
    r = coco.encode(np.asfortranarray(mask.astype(np.uint8)))
    return {"size": [int(x) for x in r["size"]], "counts": r["counts"].decode("ascii")}


def instances(island):
    h, w = island.shape
    neighbour = np.zeros_like(island)
    neighbour[h // 3 : 2 * h // 3, w // 40 : w // 10] = True
    neighbour &= ~island
    ys, xs = np.nonzero(island)
    house = np.zeros_like(island)
    if len(ys):
        cy, cx = int(np.median(ys)), int(np.median(xs))
        house[max(cy - 3, 0) : cy + 3, max(cx - 3, 0) : cx + 3] = True
        house &= island
    sea = ~island & ~neighbour
    return {"island": island, "sea": sea, "neighbour": neighbour, "house": house}


files = sorted(src.glob("*.png"))
results, images, annotations = [], [], []
for k, f in enumerate(files):
    island = np.array(Image.open(f).convert("L")) > 0
    parts = instances(island)
    if kind == "ids":
        ids = np.zeros(island.shape, np.uint16)
        ids[parts["neighbour"]] = 3
        ids[island] = 9
        Image.fromarray(ids).save(dst / f.name)
        continue
    anns = [
        {"segmentation": rle(m), "area": int(m.sum()), "predicted_iou": 0.9, "stability_score": 0.95}
        for name, m in parts.items()
        if m.any()
    ]
    if kind == "coco-frames":
        (dst / (f.stem + ".json")).write_text(json.dumps(anns))
    elif kind == "coco-results":
        results += [dict(a, image_id=k + 1, score=0.9) for a in anns]
    elif kind == "coco-dataset":
        images.append({"id": 100 + k, "file_name": f.name, "height": island.shape[0], "width": island.shape[1]})
        annotations += [dict(a, image_id=100 + k, id=len(annotations) + i) for i, a in enumerate(anns)]
    else:
        sys.exit(f"unknown kind {kind}")
if kind == "coco-results":
    (dst / "masks.json").write_text(json.dumps(results))
elif kind == "coco-dataset":
    (dst / "instances.json").write_text(json.dumps({"images": images[::-1], "annotations": annotations}))
print(len(list(dst.iterdir())))
