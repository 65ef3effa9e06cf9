#!/usr/bin/env python3
"""Writes the tiny ONNX models that atoll's inference tests run (tests/models/).

    python3 -m pip install onnx==1.23.2 numpy
    python3 tools/make_onnx_models.py            # writes tests/models/*.onnx and orbit.json

Deterministic: the same onnx version writes the same bytes. The models are built with the onnx
helper API only (no training, no torch) so that their outputs are known functions of the input:

- pi3_orbit.onnx, a Pi3-like reconstructor. Input `imgs` B×N×3×H×W float in [0, 1] (any H, W).
  Each test frame carries its index in its red channel (red = index / 255 everywhere). The graph
  decodes the index, gathers that frame's true camera-to-world pose (ENU metres, OpenCV axes) from
  a constant table, intersects every pixel's ray with the ground plane z = 0 (pinhole with the
  vertical field of view below, principal point at the centre, pixel centres at +0.5) and then
  moves points and poses into a random similarity frame chosen by the index of the chunk's first
  frame, so every chunk lives in its own frame as Pi3's chunks do. Outputs: `points`
  B×N×H×W×3, `conf` B×N×H×W×1 (logits, a smooth pattern), `camera_poses` B×N×4×4.
- segment_green.onnx, a binary segmenter. Input `image` 1×3×H×W in [0, 1], output `logits`
  1×1×H×W = 20·(green − blue): island where green exceeds blue.
- bad_rank.onnx: input of rank 3 (3×H×W), for the error test.
- sam_encoder.onnx / sam_encoder_hwc.onnx / sam_decoder.onnx, sam2_encoder.onnx /
  sam2_decoder.onnx, efficient_sam_vitt_encoder.onnx / efficient_sam_vitt_decoder.onnx: tiny
  SAM-family pairs with the public exports' tensor names whose best mask is the green pixels
  near the first prompt point (tools/sam_models.py).
- vggt_orbit.onnx, a VGGT-like reconstructor with the public export's tensor names, ranks and
  dtypes (`input_images` S×3×H×W → `pose_enc`, `depth`, `depth_conf`, `world_points`,
  `world_points_conf`) answering from the same orbit in VGGT's conventions: the chunk's first
  camera as the world at a random scale, world-to-camera pose encodings (tools/vggt_model.py).

orbit.json records the pose table, the camera model and the island disc that the tests render
and measure against.
"""

import json
import math
import os

import numpy as np
import onnx
from onnx import TensorProto, helper
from onnx_nodes import const, f32, i64, pixel_rays

import sam_models
import vggt_model

OPSET = 17
IR_VERSION = 8
FRAMES = 128
FOV_VERTICAL_DEG = 40.0
ORBIT_RADIUS_M = 300.0
ORBIT_ALTITUDE_M = 300.0
DEGREES_PER_FRAME = 3.0
ISLAND_RADIUS_M = 90.0
ORIGIN = {"latitude": -17.55, "longitude": -149.85, "height_m": 0.0}
SEED = 20240601

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "tests", "models")


def look_at(centre, target):
    """Camera-to-world rotation, OpenCV axes (x right, y down, z forward), ENU world."""
    z = target - centre
    z = z / np.linalg.norm(z)
    x = np.cross(z, np.array([0.0, 0.0, 1.0]))
    x = x / np.linalg.norm(x)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=1)


def orbit_poses():
    poses = []
    for i in range(FRAMES):
        theta = math.radians(DEGREES_PER_FRAME * i)
        radius = ORBIT_RADIUS_M * (1.0 + 0.05 * math.sin(2.0 * theta))
        altitude = ORBIT_ALTITUDE_M * (1.0 + 0.08 * math.sin(3.0 * theta))
        c = np.array([radius * math.cos(theta), radius * math.sin(theta), altitude])
        target = np.array([10.0 * math.sin(theta), -10.0 * math.cos(theta), 0.0])
        m = np.eye(4)
        m[:3, :3] = look_at(c, target)
        m[:3, 3] = c
        poses.append(m)
    return np.array(poses)


def random_similarities(rng):
    sims, unscale = [], []
    for _ in range(FRAMES):
        q = rng.normal(size=4)
        q = q / np.linalg.norm(q)
        w, x, y, z = q
        r = np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
            ]
        )
        s = math.exp(rng.uniform(math.log(0.2), math.log(5.0)))
        m = np.eye(4)
        m[:3, :3] = s * r
        m[:3, 3] = rng.uniform(-1000.0, 1000.0, size=3)
        sims.append(m)
        unscale.append(np.diag([1.0 / s, 1.0 / s, 1.0 / s, 1.0]))
    return np.array(sims), np.array(unscale)





def save(model, name):
    model.ir_version = IR_VERSION
    onnx.checker.check_model(model, full_check=True)
    path = os.path.join(OUT, name)
    with open(path, "wb") as f:
        f.write(model.SerializeToString())
    print(f"{path}: {os.path.getsize(path)} bytes")


def pi3_model(poses, sims, unscale):
    n = helper.make_node
    k = 1.0 / (2.0 * math.tan(math.radians(FOV_VERTICAL_DEG) / 2.0))
    nodes = [
        const("pose_table", poses.astype(np.float32)),
        const("sim_table", sims.astype(np.float32)),
        const("unscale_table", unscale.astype(np.float32)),
        const("i0", i64(0)),
        const("i1", i64(1)),
        const("i2", i64(2)),
        const("i3", i64(3)),
        const("i4", i64(4)),
        const("ax0", i64([0])),
        const("ax1", i64([1])),
        const("axm1", i64([-1])),
        const("half", f32(0.5)),
        const("one", f32(1.0)),
        const("k", f32(k)),
        const("levels", f32(255.0)),
        # Image size and pixel-centre grids.
        n("Shape", ["imgs"], ["shape"]),
        n("Gather", ["shape", "i0"], ["B"]),
        n("Gather", ["shape", "i1"], ["N"]),
        n("Gather", ["shape", "i3"], ["H"]),
        n("Gather", ["shape", "i4"], ["W"]),
        *pixel_rays(),
        const("flat_shape", i64([1, 1, -1, 3])),
        n("Reshape", ["dirs_cam", "flat_shape"], ["dirs_flat"]),
        # Frame index from the red channel.
        n("Gather", ["imgs", "i0"], ["red"], axis=2),
        n("ReduceMean", ["red"], ["red_mean"], axes=[2, 3], keepdims=0),
        n("Mul", ["red_mean", "levels"], ["red_levels"]),
        n("Round", ["red_levels"], ["index_f"]),
        n("Cast", ["index_f"], ["index"], to=TensorProto.INT64),
        # True poses and ray-plane intersection.
        n("Gather", ["pose_table", "index"], ["pose"], axis=0),
        const("s0", i64([0, 0])),
        const("s3", i64([3, 3])),
        const("s34", i64([3, 4])),
        const("ax23", i64([2, 3])),
        n("Slice", ["pose", "s0", "s3", "ax23"], ["rot"]),
        const("c_lo", i64([0, 3])),
        n("Slice", ["pose", "c_lo", "s34", "ax23"], ["centre_col"]),
        n("Squeeze", ["centre_col", "axm1"], ["centre"]),
        n("Transpose", ["rot"], ["rot_t"], perm=[0, 1, 3, 2]),
        n("MatMul", ["dirs_flat", "rot_t"], ["dirs_world"]),
        n("Gather", ["dirs_world", "i2"], ["dz"], axis=3),
        n("Gather", ["centre", "i2"], ["cz"], axis=2),
        n("Unsqueeze", ["cz", "axm1"], ["cz1"]),
        n("Neg", ["cz1"], ["neg_cz"]),
        n("Div", ["neg_cz", "dz"], ["lam"]),
        n("Unsqueeze", ["lam", "axm1"], ["lam1"]),
        n("Mul", ["lam1", "dirs_world"], ["offset"]),
        const("ax2", i64([2])),
        n("Unsqueeze", ["centre", "ax2"], ["centre1"]),
        n("Add", ["centre1", "offset"], ["ground"]),
        # The chunk's similarity frame.
        n("Gather", ["index", "i0"], ["first"], axis=1),
        n("Gather", ["sim_table", "first"], ["sim"], axis=0),
        n("Gather", ["unscale_table", "first"], ["unscale"], axis=0),
        const("a12", i64([1, 2])),
        const("z2", i64([0, 0])),
        n("Slice", ["sim", "z2", "s3", "a12"], ["sr"]),
        n("Slice", ["sim", "c_lo", "s34", "a12"], ["t_col"]),
        n("Squeeze", ["t_col", "axm1"], ["t"]),
        n("Transpose", ["sr"], ["sr_t"], perm=[0, 2, 1]),
        n("Unsqueeze", ["sr_t", "ax1"], ["sr_t1"]),
        n("MatMul", ["ground", "sr_t1"], ["rotated"]),
        const("ax12", i64([1, 2])),
        n("Unsqueeze", ["t", "ax12"], ["t1"]),
        n("Add", ["rotated", "t1"], ["points_flat"]),
        const("three", i64([3])),
        n("Unsqueeze", ["B", "ax0"], ["B1"]),
        n("Unsqueeze", ["N", "ax0"], ["N1"]),
        n("Concat", ["B1", "N1", "H1", "W1", "three"], ["points_shape"], axis=0),
        n("Reshape", ["points_flat", "points_shape"], ["points"]),
        n("Unsqueeze", ["sim", "ax1"], ["sim1"]),
        n("Unsqueeze", ["unscale", "ax1"], ["unscale1"]),
        n("MatMul", ["sim1", "pose"], ["pose_sim"]),
        n("MatMul", ["pose_sim", "unscale1"], ["camera_poses"]),
        # Confidence logits: 2 + 2·sin(0.37·u + 0.23·v + 0.1·index), in [0, 4].
        const("cu", f32(0.37)),
        const("cv", f32(0.23)),
        const("ci", f32(0.1)),
        const("two", f32(2.0)),
        n("Mul", ["X", "f"], ["Xpx"]),
        n("Mul", ["Y", "f"], ["Ypx"]),
        n("Mul", ["Xpx", "cu"], ["pu"]),
        n("Mul", ["Ypx", "cv"], ["pv"]),
        n("Add", ["pu", "pv"], ["puv"]),
        n("Mul", ["index_f", "ci"], ["pi"]),
        const("ax23b", i64([2, 3])),
        n("Unsqueeze", ["pi", "ax23b"], ["pi1"]),
        n("Add", ["puv", "pi1"], ["phase"]),
        n("Sin", ["phase"], ["wave"]),
        n("Mul", ["wave", "two"], ["wave2"]),
        n("Add", ["wave2", "two"], ["conf4"]),
        n("Unsqueeze", ["conf4", "axm1"], ["conf"]),
    ]
    dims = ["B", "N", 3, "H", "W"]
    graph = helper.make_graph(
        nodes,
        "pi3_orbit",
        [helper.make_tensor_value_info("imgs", TensorProto.FLOAT, dims)],
        [
            helper.make_tensor_value_info("points", TensorProto.FLOAT, ["B", "N", "H", "W", 3]),
            helper.make_tensor_value_info("conf", TensorProto.FLOAT, ["B", "N", "H", "W", 1]),
            helper.make_tensor_value_info("camera_poses", TensorProto.FLOAT, ["B", "N", 4, 4]),
        ],
    )
    return helper.make_model(
        graph,
        opset_imports=[helper.make_opsetid("", OPSET)],
        producer_name="atoll tools/make_onnx_models.py",
    )


def segment_model():
    n = helper.make_node
    nodes = [
        const("g", i64([1])),
        const("b", i64([2])),
        const("gain", f32(20.0)),
        n("Gather", ["image", "g"], ["green"], axis=1),
        n("Gather", ["image", "b"], ["blue"], axis=1),
        n("Sub", ["green", "blue"], ["diff"]),
        n("Mul", ["diff", "gain"], ["logits"]),
    ]
    graph = helper.make_graph(
        nodes,
        "segment_green",
        [helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, 3, "H", "W"])],
        [helper.make_tensor_value_info("logits", TensorProto.FLOAT, [1, 1, "H", "W"])],
    )
    return helper.make_model(
        graph,
        opset_imports=[helper.make_opsetid("", OPSET)],
        producer_name="atoll tools/make_onnx_models.py",
    )


def bad_rank_model():
    graph = helper.make_graph(
        [helper.make_node("Identity", ["imgs"], ["points"])],
        "bad_rank",
        [helper.make_tensor_value_info("imgs", TensorProto.FLOAT, [3, "H", "W"])],
        [helper.make_tensor_value_info("points", TensorProto.FLOAT, [3, "H", "W"])],
    )
    return helper.make_model(
        graph,
        opset_imports=[helper.make_opsetid("", OPSET)],
        producer_name="atoll tools/make_onnx_models.py",
    )


def main():
    os.makedirs(OUT, exist_ok=True)
    rng = np.random.default_rng(SEED)
    poses = orbit_poses()
    sims, unscale = random_similarities(rng)
    save(pi3_model(poses, sims, unscale), "pi3_orbit.onnx")
    save(segment_model(), "segment_green.onnx")
    save(bad_rank_model(), "bad_rank.onnx")
    for name, m in sam_models.all_models():
        save(m, name)
    producer = "atoll tools/make_onnx_models.py"
    save(vggt_model.vggt_model(poses, FOV_VERTICAL_DEG, OPSET, producer), "vggt_orbit.onnx")
    orbit = {
        "description": "Truth of pi3_orbit.onnx: camera-to-world poses (row-major 4x4, ENU "
        "metres at origin, OpenCV axes) of the frame whose red channel is index/255; pinhole "
        "with fov_vertical_deg, principal point at the image centre; ground plane z = 0; "
        "island = disc of island_radius_m around the ENU origin. Written by "
        "tools/make_onnx_models.py.",
        "fov_vertical_deg": FOV_VERTICAL_DEG,
        "island_radius_m": ISLAND_RADIUS_M,
        "origin": ORIGIN,
        "poses": [[float(v) for v in p.reshape(-1)] for p in poses],
    }
    with open(os.path.join(OUT, "orbit.json"), "w") as f:
        json.dump(orbit, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
