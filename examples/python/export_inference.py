#!/usr/bin/env python3
"""Writes per-frame model outputs in the layout disc_replay reads (disc/io/datasets/inference.hpp).

For each frame of an RGB-D sequence it runs the models of the DISC paper and writes

    OUT/frame_%06d/masks.png         16-bit single-channel label image, H x W:
                                     0 = no mask, k > 0 = mask k - 1
    OUT/frame_%06d/confidences.npy   float32 [N], one per mask
    OUT/frame_%06d/dino.npy          float32 (float16 with --half) [h, w, C] DINOv2 patch features
    OUT/frame_%06d/clip.npy          float32 (float16 with --half) [h, w, C] CLIP patch features
    OUT/frame_%06d/clip_global.npy   float32 (float16 with --half) [C] global CLIP embedding

where %06d is the dataset's frame number (disc::io::frame_info::id, the number disc_replay prints
as "id=").

Models (real mode):
  * masks: FastSAM (ultralytics, --fastsam weights, default FastSAM-x.pt); overlapping masks are
    painted largest first, so a smaller mask on top keeps its pixels, and masks left without a
    pixel are dropped (with their confidences);
  * DINO: dinov2_vits14_reg through torch.hub, the normalised patch tokens (384 channels);
  * CLIP: open_clip ViT-L-14 (laion2b_s32b_b82k), dense patch features in MaskCLIP style: the
    image goes through all blocks but the last; in the last block the query-key attention is
    skipped and the value embedding of every token goes through the attention's output
    projection, the residual and the MLP, then ln_post and the visual projection into the text
    space (768 channels); the positional embedding is interpolated to the input's patch grid.
    The global embedding is the model's ordinary image embedding, L2-normalised.

This machine cannot run the real mode: it has no torch, no model weights and no network access to
fetch them, so that code path is untested here. It needs torch, torchvision, numpy, Pillow,
ultralytics and open_clip_torch, and downloads the weights on first use.

--fake writes random data of the same layout with the standard library only (no numpy): the
labels are a grid of rectangles, the numbers come from a seeded splitmix64 stream (see
fake_frame), so a test can recompute every value exactly. Both modes write through the same
functions (inference_layout.py: write_frame, write_npy, write_png16).

Examples:
  export_inference.py --dataset ../shared/data/replica_room0 --format replica --out DIR
  export_inference.py --frames-file frames.txt --out DIR      # lines "frame_id image_path"
  export_inference.py --fake --out DIR --frames 0,1,2 --width 1200 --height 680
"""

import argparse
import array
import glob
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from inference_layout import float32_array, numpy_array, write_frame  # noqa: E402

# ----------------------------------------------------------------------------------------------
# --fake: seeded random data of the same layout (tests/tools/inference_fake.cpp recomputes it)

MASK64 = (1 << 64) - 1
FAKE_BLOCKS = (6, 4)  # mask rectangles across, down; every fourth one is left without a mask


class SplitMix64:
    def __init__(self, seed):
        self.state = seed & MASK64

    def next(self):
        self.state = (self.state + 0x9E3779B97F4A7C15) & MASK64
        z = self.state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK64
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK64
        return z ^ (z >> 31)

    def unit(self):
        """A float32-exact value in [-1, 1): a 24-bit integer k as (k - 2^23) / 2^23."""
        return ((self.next() >> 40) - (1 << 23)) / float(1 << 23)


def fake_labels(width, height):
    """The rectangles' label image (big-endian uint16 bytes) and the mask count."""
    bx, by = FAKE_BLOCKS
    ids, n = [], 0
    for b in range(bx * by):
        ids.append(0 if b % 4 == 3 else n + 1)
        n += 0 if b % 4 == 3 else 1
    rows = []
    for r in range(by):
        row = array.array("H", (ids[r * bx + u * bx // width] for u in range(width)))
        if sys.byteorder == "little":
            row.byteswap()
        rows.append((height * (r + 1) // by - height * r // by, row.tobytes()))
    return b"".join(line * count for count, line in rows), n


def fake_frame(out, frame_id, width, height, seed, dino_shape, clip_shape):
    """Frame `frame_id`: the stream seeded with seed * 1000003 + frame_id draws, in order, the
    confidences (0.75 + unit / 4), dino, clip and clip_global (unit values)."""
    rng = SplitMix64(seed * 1000003 + frame_id)
    labels, n = fake_labels(width, height)
    conf = float32_array((n,), [0.75 + rng.unit() / 4 for _ in range(n)])

    def grid(shape):
        count = shape[0] * shape[1] * shape[2]
        return float32_array(shape, [rng.unit() for _ in range(count)])

    dino = grid(dino_shape)
    clip = grid(clip_shape)
    clip_global = float32_array((clip_shape[2],), [rng.unit() for _ in range(clip_shape[2])])
    write_frame(out, frame_id, width, height, labels, conf, dino, clip, clip_global)


# ----------------------------------------------------------------------------------------------
# Real mode: FastSAM, DINOv2, open_clip (not runnable on this machine; see the docstring)

IMAGENET_MEAN, IMAGENET_STD = (0.485, 0.456, 0.406), (0.229, 0.224, 0.225)


def list_frames(root, fmt, stride):
    """(frame_id, colour image) pairs of a Replica, 7-Scenes or ScanNet sequence, named as the
    C++ readers name them."""
    patterns = {
        "replica": ("results/frame*.jpg", r"frame(\d+)\.jpg$"),
        "7scenes": ("frame-*.color.*", r"frame-(\d+)\.color\.\w+$"),
        "scannet": ("color/*.jpg", r"(\d+)\.jpg$"),
    }
    if fmt not in patterns:
        sys.exit("--format is replica, 7scenes or scannet (TUM: use --frames-file)")
    pattern, regex = patterns[fmt]
    found = []
    for path in glob.glob(os.path.join(root, pattern)):
        m = re.search(regex, path)
        if m:
            found.append((int(m.group(1)), path))
    return sorted(found)[::stride]


def read_frames_file(path):
    pairs = []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            if line.strip() and not line.startswith("#"):
                fid, image = line.split(None, 1)
                pairs.append((int(fid), image.strip()))
    return pairs


def masks_to_labels(masks, conf):
    """FastSAM's N x H x W boolean masks as a label image (largest painted first) and the
    confidences of the masks that kept a pixel, renumbered 1..N."""
    import numpy as np

    h, w = masks.shape[1:]
    labels = np.zeros((h, w), np.int64)
    order = np.argsort(-masks.reshape(len(masks), -1).sum(1), kind="stable")
    for rank, idx in enumerate(order):
        labels[masks[idx]] = rank + 1
    kept = np.unique(labels[labels > 0])[:65535]
    remap = np.zeros(len(order) + 1, np.int64)
    remap[kept] = np.arange(1, len(kept) + 1)
    labels = remap[labels]
    return labels.astype(">u2").tobytes(), conf[order[kept - 1]].astype(np.float32)


def normalised_tensor(rgb, size, mean, std, device):
    """The image resized so its short side is ~`size` and both sides are multiples of 14."""
    import torch
    import torch.nn.functional as F

    h, w = rgb.shape[:2]
    scale = size / min(h, w)
    th, tw = max(14, round(h * scale / 14) * 14), max(14, round(w * scale / 14) * 14)
    x = torch.from_numpy(rgb).to(device).permute(2, 0, 1)[None].float() / 255
    x = F.interpolate(x, size=(th, tw), mode="bicubic", align_corners=False)
    m = torch.tensor(mean, device=device)[None, :, None, None]
    s = torch.tensor(std, device=device)[None, :, None, None]
    return (x - m) / s


def dino_patches(model, rgb, size, device):
    import torch

    x = normalised_tensor(rgb, size, IMAGENET_MEAN, IMAGENET_STD, device)
    with torch.no_grad():
        tokens = model.forward_features(x)["x_norm_patchtokens"][0]
    return tokens.reshape(x.shape[2] // 14, x.shape[3] // 14, -1).float().cpu().numpy()


def clip_patches(model, rgb, size, device):
    """MaskCLIP-style dense features of open_clip's VisionTransformer (see the docstring)."""
    import torch
    import torch.nn.functional as F

    v = model.visual
    mean = getattr(v, "image_mean", None) or (0.48145466, 0.4578275, 0.40821073)
    std = getattr(v, "image_std", None) or (0.26862954, 0.26130258, 0.27577711)
    x = normalised_tensor(rgb, size, mean, std, device)
    with torch.no_grad():
        x = v.conv1(x)
        gh, gw = x.shape[2:]
        x = x.flatten(2).transpose(1, 2)
        cls = v.class_embedding.to(x.dtype) + torch.zeros(1, 1, x.shape[2], device=device)
        x = torch.cat([cls, x], dim=1)
        pos = v.positional_embedding.to(x.dtype)
        g = int(round((pos.shape[0] - 1) ** 0.5))
        grid = pos[1:].reshape(1, g, g, -1).permute(0, 3, 1, 2)
        grid = F.interpolate(grid, size=(gh, gw), mode="bicubic", align_corners=False)
        x = x + torch.cat([pos[:1], grid.permute(0, 2, 3, 1).reshape(gh * gw, -1)])[None]
        x = v.ln_pre(v.patch_dropout(x))
        batch_first = getattr(v.transformer, "batch_first", True)
        if not batch_first:
            x = x.transpose(0, 1)
        blocks = v.transformer.resblocks
        for block in blocks[:-1]:
            x = block(x)
        last = blocks[-1]
        d = x.shape[-1]
        value = F.linear(last.ln_1(x), last.attn.in_proj_weight[2 * d:],
                         last.attn.in_proj_bias[2 * d:])
        x = x + last.attn.out_proj(value)
        x = x + last.mlp(last.ln_2(x))
        if not batch_first:
            x = x.transpose(0, 1)
        x = v.ln_post(x[:, 1:, :]) @ v.proj
    return x[0].reshape(gh, gw, -1).float().cpu().numpy()


def clip_global(model, preprocess, image, device):
    import torch

    with torch.no_grad():
        e = model.encode_image(preprocess(image)[None].to(device))[0].float()
    return (e / e.norm()).cpu().numpy()


def run_models(args, frames):
    import numpy as np
    import open_clip
    import torch
    from PIL import Image
    from ultralytics import FastSAM

    device = args.device
    sam = FastSAM(args.fastsam)
    dino = torch.hub.load("facebookresearch/dinov2", "dinov2_vits14_reg").to(device).eval()
    clip, _, preprocess = open_clip.create_model_and_transforms(
        "ViT-L-14", pretrained="laion2b_s32b_b82k", device=device)
    clip.eval()
    for n, (fid, path) in enumerate(frames, 1):
        image = Image.open(path).convert("RGB")
        rgb = np.asarray(image)
        h, w = rgb.shape[:2]
        res = sam(path, device=device, retina_masks=True, imgsz=args.sam_size, conf=args.sam_conf,
                  iou=0.9, verbose=False)[0]
        if res.masks is None:
            masks, conf = np.zeros((0, h, w), bool), np.zeros(0, np.float32)
        else:
            masks = res.masks.data.cpu().numpy().astype(bool)
            conf = res.boxes.conf.cpu().numpy()
        labels, conf = masks_to_labels(masks, conf)
        write_frame(args.out, fid, w, h, labels, numpy_array(conf),
                    numpy_array(dino_patches(dino, rgb, args.dino_size, device), args.half),
                    numpy_array(clip_patches(clip, rgb, args.clip_size, device), args.half),
                    numpy_array(clip_global(clip, preprocess, image, device), args.half))
        print("frame %d/%d id=%d: %d masks" % (n, len(frames), fid, conf.shape[0]), flush=True)


# ----------------------------------------------------------------------------------------------


def shape3(text):
    parts = [int(p) for p in text.split("x")]
    if len(parts) != 3 or min(parts) < 1:
        raise argparse.ArgumentTypeError("expected HxWxC, e.g. 4x6x8")
    return tuple(parts)


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", required=True, help="the output folder DIR")
    p.add_argument("--fake", action="store_true", help="random data, standard library only")
    p.add_argument("--frames", help="--fake: comma-separated frame ids")
    p.add_argument("--width", type=int, help="--fake: image width")
    p.add_argument("--height", type=int, help="--fake: image height")
    p.add_argument("--seed", type=int, default=1, help="--fake: stream seed (default 1)")
    p.add_argument("--dino-grid", type=shape3, default=(8, 10, 16), help="--fake: HxWxC")
    p.add_argument("--clip-grid", type=shape3, default=(6, 8, 12), help="--fake: HxWxC")
    p.add_argument("--dataset", help="real: sequence root (with --format)")
    p.add_argument("--format", help="real: replica, 7scenes or scannet")
    p.add_argument("--frames-file", help="real: lines 'frame_id image_path'")
    p.add_argument("--stride", type=int, default=1, help="real: every N-th frame of --dataset")
    p.add_argument("--device", default="cuda")
    p.add_argument("--fastsam", default="FastSAM-x.pt")
    p.add_argument("--sam-size", type=int, default=1024)
    p.add_argument("--sam-conf", type=float, default=0.4)
    p.add_argument("--dino-size", type=int, default=448, help="short side fed to DINOv2")
    p.add_argument("--clip-size", type=int, default=448, help="short side fed to CLIP")
    p.add_argument("--half", action="store_true", help="float16 feature files")
    args = p.parse_args(argv)
    if args.fake:
        if args.frames is None or args.width is None or args.height is None:
            p.error("--fake needs --frames, --width and --height")
        if args.width < FAKE_BLOCKS[0] or args.height < FAKE_BLOCKS[1]:
            p.error("--fake: the image must be at least %d x %d" % FAKE_BLOCKS)
    elif (args.dataset is None) == (args.frames_file is None):
        p.error("give --dataset with --format, or --frames-file (or --fake)")
    return args


def main(argv):
    args = parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    if args.fake:
        ids = [int(f) for f in args.frames.split(",")]
        for fid in ids:
            fake_frame(args.out, fid, args.width, args.height, args.seed, args.dino_grid,
                       args.clip_grid)
        print("wrote %d fake frames to %s" % (len(ids), args.out))
        return 0
    frames = (read_frames_file(args.frames_file) if args.frames_file else
              list_frames(args.dataset, args.format, args.stride))
    if not frames:
        sys.exit("no frames found")
    run_models(args, frames)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
