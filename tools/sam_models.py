"""Tiny SAM-family graphs for atoll's prompted-segmentation tests (imported by
make_onnx_models.py). Each pair has exactly the input and output names, ranks and dtypes of a
public export -- samexporter's SAM (both encoder inputs), a SAM 2 export, EfficientSAM's
encoder/decoder -- but computes a known function, so the plumbing can be checked:

- encoder: "embedding" channel = 20 * (green - blue) - 2 of the frame as the family lays it
  out (SAM: long side 1024 and padding; SAM 2: stretched to 1024x1024; EfficientSAM: stretched
  inside the graph), average-pooled to 64x64 and repeated over 256 channels.
- decoder: three candidate masks over a 256x256 grid covering the encoder's 1024x1024 input,
  logit_k = min(E, R_k - d) with E the embedding upsampled to 256x256, d the grid distance to
  the first prompt point and R = 12, 64, 10000 grid cells; scores (0.6, 0.9, 0.3) * s where
  s = sigmoid(E / 4) at the prompt. So the best mask is the green pixels within 64 cells of the
  prompt, scored ~0.83 when the prompt is on green (the island) and ~0 on blue (the sea).
  Every other input is consumed with weight 0 so that no runtime drops it.
"""

import numpy as np
from onnx import TensorProto, helper
from onnx_nodes import const, f32, i64

OPSET = 17
SIDE = 1024
GRID = 256
RADII = [12.0, 64.0, 10000.0]
WEIGHTS = [0.6, 0.9, 0.3]
SAM_MEAN_255 = [123.675, 116.28, 103.53]
SAM_STD_255 = [58.395, 57.12, 57.375]
IMAGENET_MEAN = [0.485, 0.456, 0.406]
IMAGENET_STD = [0.229, 0.224, 0.225]

n = helper.make_node





def vi(name, dtype, dims):
    return helper.make_tensor_value_info(name, dtype, dims)


def model(nodes, name, inputs, outputs):
    graph = helper.make_graph(nodes, name, inputs, outputs)
    return helper.make_model(
        graph,
        opset_imports=[helper.make_opsetid("", OPSET)],
        producer_name="atoll tools/make_onnx_models.py",
    )


def embed_from_rgb01(x, out, p):
    """Nodes: 1x3x1024x1024 RGB in [0, 1] named x -> 1x256x64x64 embedding named out."""
    return [
        const(p + "g_i", i64([1])),
        const(p + "b_i", i64([2])),
        n("Gather", [x, p + "g_i"], [p + "g"], axis=1),
        n("Gather", [x, p + "b_i"], [p + "b"], axis=1),
        n("Sub", [p + "g", p + "b"], [p + "d"]),
        const(p + "gain", f32(20.0)),
        const(p + "bias", f32(2.0)),
        n("Mul", [p + "d", p + "gain"], [p + "d20"]),
        n("Sub", [p + "d20", p + "bias"], [p + "e1"]),
        n("AveragePool", [p + "e1"], [p + "e64"], kernel_shape=[16, 16], strides=[16, 16]),
        const(p + "reps", i64([1, 256, 1, 1])),
        n("Tile", [p + "e64", p + "reps"], [out]),
    ]


def unnormalise(x, out, mean, std, p):
    """Nodes: x normalised by (v - mean) / std per channel -> out = x * std + mean."""
    return [
        const(p + "std", f32(std).reshape(1, 3, 1, 1)),
        const(p + "mean", f32(mean).reshape(1, 3, 1, 1)),
        n("Mul", [x, p + "std"], [p + "xs"]),
        n("Add", [p + "xs", p + "mean"], [out]),
    ]


def zero_use(names, out, p):
    """Nodes: out = 0 * sum of the means of `names` (a scalar), so every input is consumed."""
    nodes, terms = [], []
    for k, name in enumerate(names):
        nodes.append(n("ReduceMean", [name], [f"{p}m{k}"], keepdims=0))
        nodes.append(n("Cast", [f"{p}m{k}"], [f"{p}c{k}"], to=TensorProto.FLOAT))
        terms.append(f"{p}c{k}")
    nodes.append(n("Sum", terms, [p + "sum"]))
    nodes.append(const(p + "zero", f32(0.0)))
    nodes.append(n("Mul", [p + "sum", p + "zero"], [out]))
    return nodes


def low_res_masks(emb, cx, cy, used, masks, scores, p):
    """Nodes: embedding + prompt centre (cx, cy in 256-grid continuous cells, scalars) ->
    masks 1x3x256x256 and scores 1x3."""
    g = np.arange(GRID, dtype=np.float32) + 0.5
    nodes = [
        const(p + "c0", i64([0])),
        const(p + "c1", i64([1])),
        const(p + "ax1", i64([1])),
        n("Slice", [emb, p + "c0", p + "c1", p + "ax1"], [p + "e0"]),
        const(p + "up", f32([1, 1, 4, 4])),
        n("Resize", [p + "e0", "", p + "up"], [p + "E"], mode="linear"),
        const(p + "gx", g.reshape(1, 1, 1, GRID)),
        const(p + "gy", g.reshape(1, 1, GRID, 1)),
        n("Sub", [p + "gx", cx], [p + "dx"]),
        n("Sub", [p + "gy", cy], [p + "dy"]),
        n("Mul", [p + "dx", p + "dx"], [p + "dx2"]),
        n("Mul", [p + "dy", p + "dy"], [p + "dy2"]),
        n("Add", [p + "dx2", p + "dy2"], [p + "d2"]),
        n("Sqrt", [p + "d2"], [p + "d"]),
        const(p + "radii", f32(RADII).reshape(1, 3, 1, 1)),
        n("Sub", [p + "radii", p + "d"], [p + "disc"]),
        n("Min", [p + "E", p + "disc"], [p + "m"]),
        n("Add", [p + "m", used], [masks]),
        # The embedding at the prompt's cell.
        n("Floor", [cx], [p + "fx"]),
        n("Floor", [cy], [p + "fy"]),
        const(p + "lo", f32(0.0)),
        const(p + "hi", f32(GRID - 1)),
        n("Clip", [p + "fx", p + "lo", p + "hi"], [p + "cfx"]),
        n("Clip", [p + "fy", p + "lo", p + "hi"], [p + "cfy"]),
        const(p + "gridf", f32(GRID)),
        n("Mul", [p + "cfy", p + "gridf"], [p + "row"]),
        n("Add", [p + "row", p + "cfx"], [p + "idxf"]),
        n("Cast", [p + "idxf"], [p + "idx"], to=TensorProto.INT64),
        const(p + "flat", i64([-1])),
        n("Reshape", [p + "E", p + "flat"], [p + "Ef"]),
        n("Gather", [p + "Ef", p + "idx"], [p + "at"], axis=0),
        const(p + "quarter", f32(0.25)),
        n("Mul", [p + "at", p + "quarter"], [p + "at4"]),
        n("Sigmoid", [p + "at4"], [p + "s"]),
        const(p + "w", f32(WEIGHTS).reshape(1, 3)),
        n("Mul", [p + "w", p + "s"], [p + "sc"]),
        n("Add", [p + "sc", used], [scores]),
    ]
    return nodes


def first_point(coords, p, index_axes):
    """Nodes: the first prompt point's x and y (scalars) from coords."""
    nodes = [const(p + "zero_i", i64(0)), const(p + "one_i", i64(1))]
    cur = coords
    for k in range(index_axes):
        nodes.append(n("Gather", [cur, p + "zero_i"], [f"{p}pt{k}"], axis=0))
        cur = f"{p}pt{k}"
    nodes.append(n("Gather", [cur, p + "zero_i"], [p + "x"], axis=0))
    nodes.append(n("Gather", [cur, p + "one_i"], [p + "y"], axis=0))
    return nodes


def sam_encoder(hwc):
    """samexporter's SAM encoder: input_image HxWx3 (0..255, normalised and padded in the
    graph) or images 1x3x1024x1024 (normalised, padded); output image_embeddings."""
    if hwc:
        nodes = [
            n("Transpose", ["input_image"], ["chw"], perm=[2, 0, 1]),
            const("mean255", f32(SAM_MEAN_255).reshape(3, 1, 1)),
            const("std255", f32(SAM_STD_255).reshape(3, 1, 1)),
            n("Sub", ["chw", "mean255"], ["centred"]),
            n("Div", ["centred", "std255"], ["normed"]),
            n("Shape", ["normed"], ["shape"]),
            const("hw_idx", i64([1, 2])),
            n("Gather", ["shape", "hw_idx"], ["hw"]),
            const("side", i64([SIDE, SIDE])),
            n("Sub", ["side", "hw"], ["pad_hw"]),
            const("zeros4", i64([0, 0, 0, 0])),
            const("zero1", i64([0, 0])),
            n("Concat", ["zeros4", "zero1", "pad_hw"], ["pads"], axis=0),
            const("ax0", i64([0])),
            n("Unsqueeze", ["normed", "ax0"], ["normed4"]),
            n("Pad", ["normed4", "pads"], ["images_in"]),
        ]
        source = "images_in"
        inp = vi("input_image", TensorProto.FLOAT, ["image_height", "image_width", 3])
    else:
        nodes, source = [], "images"
        inp = vi("images", TensorProto.FLOAT, [1, 3, SIDE, SIDE])
    # SAM's padding is zeros after normalisation: un-normalise to [0, 1] units.
    mean01 = [m / 255.0 for m in SAM_MEAN_255]
    std01 = [s / 255.0 for s in SAM_STD_255]
    nodes += unnormalise(source, "rgb01", mean01, std01, "u_")
    nodes += embed_from_rgb01("rgb01", "image_embeddings", "e_")
    name = "sam_encoder_hwc" if hwc else "sam_encoder"
    return model(
        nodes,
        name,
        [inp],
        [vi("image_embeddings", TensorProto.FLOAT, [1, 256, 64, 64])],
    )


def sam_decoder():
    """samexporter's SAM decoder: masks at orig_im_size (SAM's mask_postprocessing: upscale
    to 1024, crop the padding, resize), iou_predictions, low_res_masks."""
    nodes = zero_use(
        ["point_labels", "mask_input", "has_mask_input", "orig_im_size", "image_embeddings"],
        "used",
        "z_",
    )
    nodes += first_point("point_coords", "p_", 2)
    nodes += [
        const("half", f32(0.5)),
        const("cell", f32(SIDE / GRID)),
        n("Add", ["p_x", "half"], ["px5"]),
        n("Add", ["p_y", "half"], ["py5"]),
        n("Div", ["px5", "cell"], ["cx"]),
        n("Div", ["py5", "cell"], ["cy"]),
    ]
    nodes += low_res_masks("image_embeddings", "cx", "cy", "used", "low_res_masks",
                           "iou_predictions", "l_")
    nodes += [
        const("up4", f32([1, 1, 4, 4])),
        n("Resize", ["low_res_masks", "", "up4"], ["m1024"], mode="linear"),
        # The frame's part: round(h * 1024 / max(h, w)) rows, likewise columns.
        n("ReduceMax", ["orig_im_size"], ["long"], keepdims=0),
        const("sidef", f32(SIDE)),
        n("Div", ["sidef", "long"], ["scale"]),
        n("Mul", ["orig_im_size", "scale"], ["scaled"]),
        n("Add", ["scaled", "half"], ["scaled5"]),
        n("Floor", ["scaled5"], ["scaled_f"]),
        n("Cast", ["scaled_f"], ["ends"], to=TensorProto.INT64),
        const("starts", i64([0, 0])),
        const("axes23", i64([2, 3])),
        n("Slice", ["m1024", "starts", "ends", "axes23"], ["cropped"]),
        n("Cast", ["orig_im_size"], ["hw_i"], to=TensorProto.INT64),
        const("nc", i64([1, 3])),
        n("Concat", ["nc", "hw_i"], ["sizes"], axis=0),
        n("Resize", ["cropped", "", "", "sizes"], ["masks"], mode="linear"),
    ]
    return model(
        nodes,
        "sam_decoder",
        [
            vi("image_embeddings", TensorProto.FLOAT, [1, 256, 64, 64]),
            vi("point_coords", TensorProto.FLOAT, [1, "num_points", 2]),
            vi("point_labels", TensorProto.FLOAT, [1, "num_points"]),
            vi("mask_input", TensorProto.FLOAT, [1, 1, 256, 256]),
            vi("has_mask_input", TensorProto.FLOAT, [1]),
            vi("orig_im_size", TensorProto.FLOAT, [2]),
        ],
        [
            vi("masks", TensorProto.FLOAT, [1, 3, "H", "W"]),
            vi("iou_predictions", TensorProto.FLOAT, [1, 3]),
            vi("low_res_masks", TensorProto.FLOAT, [1, 3, 256, 256]),
        ],
    )


def sam2_encoder():
    """A SAM 2 encoder: image 1x3x1024x1024 (ImageNet-normalised, stretched) -> image_embed,
    high_res_feats_0 (1x32x256x256), high_res_feats_1 (1x64x128x128)."""
    nodes = unnormalise("image", "rgb01", IMAGENET_MEAN, IMAGENET_STD, "u_")
    nodes += embed_from_rgb01("rgb01", "image_embed", "e_")
    nodes += [
        const("c0", i64([0])),
        const("c1", i64([1])),
        const("ax1", i64([1])),
        n("Slice", ["rgb01", "c0", "c1", "ax1"], ["red"]),
        n("AveragePool", ["red"], ["r256"], kernel_shape=[4, 4], strides=[4, 4]),
        n("AveragePool", ["red"], ["r128"], kernel_shape=[8, 8], strides=[8, 8]),
        const("rep32", i64([1, 32, 1, 1])),
        const("rep64", i64([1, 64, 1, 1])),
        n("Tile", ["r256", "rep32"], ["high_res_feats_0"]),
        n("Tile", ["r128", "rep64"], ["high_res_feats_1"]),
    ]
    return model(
        nodes,
        "sam2_encoder",
        [vi("image", TensorProto.FLOAT, [1, 3, SIDE, SIDE])],
        [
            vi("high_res_feats_0", TensorProto.FLOAT, [1, 32, 256, 256]),
            vi("high_res_feats_1", TensorProto.FLOAT, [1, 64, 128, 128]),
            vi("image_embed", TensorProto.FLOAT, [1, 256, 64, 64]),
        ],
    )


def sam2_decoder():
    """A SAM 2 decoder: masks as 256x256 low-res logits over the 1024x1024 input."""
    nodes = zero_use(
        ["point_labels", "mask_input", "has_mask_input", "high_res_feats_0",
         "high_res_feats_1"],
        "used",
        "z_",
    )
    nodes += first_point("point_coords", "p_", 2)
    nodes += [
        const("half", f32(0.5)),
        const("cell", f32(SIDE / GRID)),
        n("Add", ["p_x", "half"], ["px5"]),
        n("Add", ["p_y", "half"], ["py5"]),
        n("Div", ["px5", "cell"], ["cx"]),
        n("Div", ["py5", "cell"], ["cy"]),
    ]
    nodes += low_res_masks("image_embed", "cx", "cy", "used", "masks", "iou_predictions", "l_")
    return model(
        nodes,
        "sam2_decoder",
        [
            vi("image_embed", TensorProto.FLOAT, [1, 256, 64, 64]),
            vi("high_res_feats_0", TensorProto.FLOAT, [1, 32, 256, 256]),
            vi("high_res_feats_1", TensorProto.FLOAT, [1, 64, 128, 128]),
            vi("point_coords", TensorProto.FLOAT, ["num_labels", "num_points", 2]),
            vi("point_labels", TensorProto.FLOAT, ["num_labels", "num_points"]),
            vi("mask_input", TensorProto.FLOAT, ["num_labels", 1, 256, 256]),
            vi("has_mask_input", TensorProto.FLOAT, [1]),
        ],
        [
            vi("masks", TensorProto.FLOAT, ["num_labels", 3, 256, 256]),
            vi("iou_predictions", TensorProto.FLOAT, ["num_labels", 3]),
        ],
    )


def efficient_sam_encoder():
    """EfficientSAM's encoder: batched_images 1x3xHxW in [0, 1], resized to 1024x1024 in the
    graph; output image_embeddings."""
    nodes = [
        const("size1024", i64([1, 3, SIDE, SIDE])),
        n("Resize", ["batched_images", "", "", "size1024"], ["rgb01"], mode="linear"),
    ]
    nodes += embed_from_rgb01("rgb01", "image_embeddings", "e_")
    return model(
        nodes,
        "efficient_sam_vitt_encoder",
        [vi("batched_images", TensorProto.FLOAT, ["batch", 3, "height", "width"])],
        [vi("image_embeddings", TensorProto.FLOAT, [1, 256, 64, 64])],
    )


def efficient_sam_decoder():
    """EfficientSAM's decoder: points in frame pixels, orig_im_size int64 [h, w]; output_masks
    1x1x3xHxW at the frame's size, iou_predictions 1x1x3. Like the public export, one point
    per query (batched_point_coords 1xQx1x2)."""
    nodes = zero_use(["batched_point_labels", "orig_im_size"], "used", "z_")
    nodes += first_point("batched_point_coords", "p_", 3)
    nodes += [
        n("Cast", ["orig_im_size"], ["hw_f"], to=TensorProto.FLOAT),
        const("i0", i64(0)),
        const("i1", i64(1)),
        n("Gather", ["hw_f", "i0"], ["h_f"], axis=0),
        n("Gather", ["hw_f", "i1"], ["w_f"], axis=0),
        const("gridf", f32(GRID)),
        n("Mul", ["p_x", "gridf"], ["pxg"]),
        n("Mul", ["p_y", "gridf"], ["pyg"]),
        n("Div", ["pxg", "w_f"], ["cx"]),
        n("Div", ["pyg", "h_f"], ["cy"]),
    ]
    nodes += low_res_masks("image_embeddings", "cx", "cy", "used", "low", "scores2", "l_")
    nodes += [
        const("nc", i64([1, 3])),
        n("Concat", ["nc", "orig_im_size"], ["sizes"], axis=0),
        n("Resize", ["low", "", "", "sizes"], ["full"], mode="linear"),
        const("ax0", i64([0])),
        n("Unsqueeze", ["full", "ax0"], ["output_masks"]),
        n("Unsqueeze", ["scores2", "ax0"], ["iou_predictions"]),
    ]
    return model(
        nodes,
        "efficient_sam_vitt_decoder",
        [
            vi("image_embeddings", TensorProto.FLOAT, ["batch", 256, 64, 64]),
            vi("batched_point_coords", TensorProto.FLOAT, [1, "num_points", 1, 2]),
            vi("batched_point_labels", TensorProto.FLOAT, [1, "num_points", 1]),
            vi("orig_im_size", TensorProto.INT64, [2]),
        ],
        [
            vi("output_masks", TensorProto.FLOAT, [1, 1, 3, "H", "W"]),
            vi("iou_predictions", TensorProto.FLOAT, [1, 1, 3]),
        ],
    )


def all_models():
    """(file name, model) of every SAM-family test graph."""
    return [
        ("sam_encoder.onnx", sam_encoder(hwc=False)),
        ("sam_encoder_hwc.onnx", sam_encoder(hwc=True)),
        ("sam_decoder.onnx", sam_decoder()),
        ("sam2_encoder.onnx", sam2_encoder()),
        ("sam2_decoder.onnx", sam2_decoder()),
        ("efficient_sam_vitt_encoder.onnx", efficient_sam_encoder()),
        ("efficient_sam_vitt_decoder.onnx", efficient_sam_decoder()),
    ]
