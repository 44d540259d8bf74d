"""ONNX backend: real CLIP (image + text), SAM/MobileSAM, YOLO and DINOv2 run with
onnxruntime. Export recipes for real weights: docs/ONNX.md.

Interfaces (inputs and outputs by position; sizes read from static input shapes):
- CLIP image: image float32 [B,3,S,S] (CLIP mean/std) -> embedding [B,D]
- CLIP text:  input_ids int64 [B,L] (+ attention_mask int64 [B,L] when the model has a 2nd
  input) -> embedding [B,D]; tokenised with a Hugging Face tokenizer.json
- SAM encoder: image float32 [1,3,1024,1024] (longest side resized to 1024, padded, SAM
  mean/std in 0..255 units) -> image_embeddings
- SAM decoder (the official segment-anything ONNX export): image_embeddings, point_coords
  [1,N,2], point_labels [1,N], mask_input [1,1,256,256], has_mask_input [1], orig_im_size [2]
  -> masks [1,K,H,W] logits, iou_predictions [1,K], ...
- YOLO (ultralytics export): images float32 [1,3,S,S] in 0..1 (letterboxed) -> [1,4+C,N]
  (cx, cy, w, h in input pixels, then class scores); used class-agnostically
- DINOv2: pixel_values float32 [1,3,H,W] (ImageNet mean/std, multiples of 14) ->
  last_hidden_state [1,1+N,C] (class token first)
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from stages.perception.crops import mask_box, pad_box
from stages.perception.features import ViewFeatures, cell_labels, paint
from stages.perception.select import Candidate, label_image, select_levels

CLIP_MEAN = np.array([0.48145466, 0.4578275, 0.40821073], np.float32)
CLIP_STD = np.array([0.26862954, 0.26130258, 0.27577711], np.float32)
SAM_MEAN = np.array([123.675, 116.28, 103.53], np.float32)
SAM_STD = np.array([58.395, 57.12, 57.375], np.float32)
IMAGENET_MEAN = np.array([0.485, 0.456, 0.406], np.float32)
IMAGENET_STD = np.array([0.229, 0.224, 0.225], np.float32)


def _session(path: str, n_threads: int):
    import onnxruntime as ort

    opts = ort.SessionOptions()
    opts.intra_op_num_threads = max(n_threads, 1)
    opts.inter_op_num_threads = 1
    return ort.InferenceSession(path, sess_options=opts, providers=["CPUExecutionProvider"])


def _static_size(sess, default: int) -> int:
    shape = sess.get_inputs()[0].shape
    return shape[-1] if isinstance(shape[-1], int) else default


def _unit(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, np.float32)
    return x / np.maximum(np.linalg.norm(x, axis=-1, keepdims=True), 1e-12)


def encode_clip_text(session, tokenizer, texts: list[str]) -> np.ndarray:
    """CLIP text embeddings float32 [n,D] (unit rows) of texts, by an ONNX text session."""
    inputs = session.get_inputs()
    length = inputs[0].shape[-1] if isinstance(inputs[0].shape[-1], int) else 77
    ids = np.zeros((len(texts), length), np.int64)
    att = np.zeros((len(texts), length), np.int64)
    for i, enc in enumerate(tokenizer.encode_batch(list(texts))):
        # a tokenizer.json may pad (MiniLM's to 128): only the attended tokens are the text
        tok = [t for t, keep in zip(enc.ids, enc.attention_mask) if keep][:length]
        ids[i, :len(tok)] = tok
        att[i, :len(tok)] = 1
    feed = {inputs[0].name: ids}
    if len(inputs) > 1:
        feed[inputs[1].name] = att
    return _unit(session.run(None, feed)[0])


@dataclass
class OnnxModels:
    """Sessions of the five models; see the module docstring for their interfaces."""

    clip_image: object
    clip_text: object
    tokenizer: object
    sam_encoder: object
    sam_decoder: object
    yolo: object
    dino: object
    score_threshold: float = 0.25
    """YOLO confidence (max class score) below which a box is dropped."""
    part_grid: int = 3
    """SAM point prompts per object for part candidates: part_grid x part_grid inside the box."""
    max_part_share: float = 0.85
    """A part candidate covering more of its object than this duplicates it."""

    @classmethod
    def from_params(cls, params) -> "OnnxModels":
        """Open every model named in MasksParams (raises StageInputError naming a missing one)."""
        from pathlib import Path

        from pipeline.api import StageInputError
        from tokenizers import Tokenizer

        names = {"onnx_clip_image": params.onnx_clip_image, "onnx_clip_text": params.onnx_clip_text,
                 "onnx_clip_tokenizer": params.onnx_clip_tokenizer,
                 "onnx_sam_encoder": params.onnx_sam_encoder,
                 "onnx_sam_decoder": params.onnx_sam_decoder, "onnx_yolo": params.onnx_yolo,
                 "onnx_dino": params.onnx_dino}
        for key, path in names.items():
            if not path or not Path(path).exists():
                raise StageInputError(f"masks: backend 'onnx' needs masks.{key} (got {path!r}); "
                                      "export the model as in docs/ONNX.md and set its path")
        n = params.n_threads
        return cls(clip_image=_session(params.onnx_clip_image, n),
                   clip_text=_session(params.onnx_clip_text, n),
                   tokenizer=Tokenizer.from_file(params.onnx_clip_tokenizer),
                   sam_encoder=_session(params.onnx_sam_encoder, n),
                   sam_decoder=_session(params.onnx_sam_decoder, n),
                   yolo=_session(params.onnx_yolo, n), dino=_session(params.onnx_dino, n))

    @property
    def dim(self) -> int:
        """Embedding width D of the CLIP image encoder (static output shape)."""
        d = self.clip_image.get_outputs()[0].shape[-1]
        if not isinstance(d, int):
            raise ValueError("onnx: the CLIP image encoder needs a static embedding width")
        return d

    # ---- text and image embeddings -------------------------------------------------------
    def encode_text(self, texts: list[str]) -> np.ndarray:
        """texts -> float32 [n,D] unit rows."""
        return encode_clip_text(self.clip_text, self.tokenizer, texts)

    def encode_crops(self, rgb: np.ndarray, boxes: list[tuple[int, int, int, int]]) -> np.ndarray:
        """CLIP embeddings float32 [n,D] of box crops of rgb uint8 [H,W,3]."""
        if not boxes:
            return np.zeros((0, self.dim), np.float32)
        size = _static_size(self.clip_image, 224)
        batch = []
        for x0, y0, x1, y1 in boxes:
            crop = cv2.resize(rgb[y0:y1, x0:x1], (size, size), interpolation=cv2.INTER_AREA)
            batch.append(((crop.astype(np.float32) / 255.0 - CLIP_MEAN) / CLIP_STD).transpose(2, 0, 1))
        x = np.stack(batch).astype(np.float32)
        return _unit(self.clip_image.run(None, {self.clip_image.get_inputs()[0].name: x})[0])

    # ---- boxes, masks, dense features ----------------------------------------------------
    def detect(self, rgb: np.ndarray) -> list[tuple[int, int, int, int]]:
        """Class-agnostic YOLO boxes (x0,y0,x1,y1) pixels after NMS (IoU 0.5)."""
        H, W = rgb.shape[:2]
        size = _static_size(self.yolo, 640)
        scale = size / max(H, W)
        canvas = np.full((size, size, 3), 114, np.uint8)
        resized = cv2.resize(rgb, (round(W * scale), round(H * scale)))
        canvas[:resized.shape[0], :resized.shape[1]] = resized
        x = canvas.astype(np.float32).transpose(2, 0, 1)[None] / 255.0
        out = self.yolo.run(None, {self.yolo.get_inputs()[0].name: x})[0][0]  # [4+C, N]
        scores = out[4:].max(axis=0)
        keep = scores >= self.score_threshold
        cx, cy, bw, bh = (out[:4, keep] / scale)
        rects = [[float(a - c / 2), float(b - d / 2), float(c), float(d)]
                 for a, b, c, d in zip(cx, cy, bw, bh)]
        idx = cv2.dnn.NMSBoxes(rects, scores[keep].tolist(), self.score_threshold, 0.5)
        boxes = []
        for i in np.asarray(idx).reshape(-1):
            x0, y0, w, h = rects[int(i)]
            b = (max(int(x0), 0), max(int(y0), 0), min(int(np.ceil(x0 + w)), W),
                 min(int(np.ceil(y0 + h)), H))
            if b[2] - b[0] >= 2 and b[3] - b[1] >= 2:
                boxes.append(b)
        return boxes

    def _sam_embed(self, rgb: np.ndarray) -> tuple[np.ndarray, float]:
        H, W = rgb.shape[:2]
        scale = 1024.0 / max(H, W)
        resized = cv2.resize(rgb, (round(W * scale), round(H * scale))).astype(np.float32)
        x = np.zeros((1024, 1024, 3), np.float32)
        x[:resized.shape[0], :resized.shape[1]] = (resized - SAM_MEAN) / SAM_STD
        emb = self.sam_encoder.run(None, {self.sam_encoder.get_inputs()[0].name:
                                          x.transpose(2, 0, 1)[None]})[0]
        return emb, scale

    def _sam_decode(self, emb: np.ndarray, scale: float, shape: tuple[int, int],
                    points: np.ndarray, labels: np.ndarray) -> list[tuple[np.ndarray, float]]:
        """(bool mask [H,W], predicted IoU) per output mask for prompts in image pixels."""
        values = {"image_embeddings": emb,
                  "point_coords": (points * scale)[None].astype(np.float32),
                  "point_labels": labels[None].astype(np.float32),
                  "mask_input": np.zeros((1, 1, 256, 256), np.float32),
                  "has_mask_input": np.zeros(1, np.float32),
                  "orig_im_size": np.array(shape, np.float32)}
        feed = {i.name: values[i.name] for i in self.sam_decoder.get_inputs()}
        masks, iou = self.sam_decoder.run(None, feed)[:2]
        return [(masks[0, k] > 0, float(iou[0, k])) for k in range(masks.shape[1])]

    def segment(self, rgb: np.ndarray) -> list[Candidate]:
        """Object candidates (SAM from YOLO boxes) then part candidates (SAM point grid)."""
        H, W = rgb.shape[:2]
        emb, scale = self._sam_embed(rgb)
        cands: list[Candidate] = []
        for box in self.detect(rgb):
            x0, y0, x1, y1 = box
            outs = self._sam_decode(emb, scale, (H, W), np.array([[x0, y0], [x1, y1]], np.float32),
                                    np.array([2, 3], np.float32))
            inside = np.zeros((H, W), bool)
            inside[y0:y1, x0:x1] = True
            m = max(outs, key=lambda t: t[1])[0] & inside
            if m.sum() < 8:
                continue
            oi = len(cands)
            cands.append(Candidate(m, mask_box(m), oi, mask_box(m)))
        for oi in range(len(cands)):
            om, ob = cands[oi].mask, cands[oi].box
            xs = np.linspace(ob[0], ob[2], self.part_grid + 2)[1:-1]
            ys = np.linspace(ob[1], ob[3], self.part_grid + 2)[1:-1]
            kept: list[np.ndarray] = []
            for px in xs:
                for py in ys:
                    if not om[int(py), int(px)]:
                        continue
                    for m, _ in self._sam_decode(emb, scale, (H, W), np.array([[px, py]], np.float32),
                                                 np.array([1], np.float32)):
                        m = m & om
                        a = m.sum()
                        if a < 8 or a > self.max_part_share * om.sum():
                            continue
                        if any((m & k).sum() / (m | k).sum() > 0.8 for k in kept):
                            continue
                        kept.append(m)
                        cands.append(Candidate(m, mask_box(m), oi, ob))
        return cands

    def dense(self, rgb: np.ndarray, out_hw: tuple[int, int]) -> np.ndarray:
        """DINOv2 patch tokens resized to out_hw -> float32 [h,w,C]."""
        size = _static_size(self.dino, 224)
        x = (cv2.resize(rgb, (size, size), interpolation=cv2.INTER_AREA).astype(np.float32) / 255.0
             - IMAGENET_MEAN) / IMAGENET_STD
        tokens = self.dino.run(None, {self.dino.get_inputs()[0].name: x.transpose(2, 0, 1)[None]})[0][0]
        g = size // 14
        grid = tokens[1:1 + g * g].reshape(g, g, -1).astype(np.float32)
        return cv2.resize(grid, (out_hw[1], out_hw[0]), interpolation=cv2.INTER_LINEAR).reshape(
            out_hw[0], out_hw[1], -1)

    def view_features(self, rgb: np.ndarray, alpha: float, gamma: float, stride: int,
                      cover: bool = True) -> ViewFeatures:
        """HSE maps of one view with the ONNX models: alpha select (with the part cover,
        select.py); object level = CLIP of the object box; part level = CLIP of the
        gamma-padded part box, painted on the part mask only; zero outside all masks of a
        level."""
        H, W = rgb.shape[:2]
        cands = self.segment(rgb)
        obj_idx, part_idx = select_levels(cands, alpha, cover)
        obj_emb = self.encode_crops(rgb, [cands[i].box for i in obj_idx])
        part_emb = self.encode_crops(rgb, [pad_box(cands[i].box, gamma, W, H) for i in part_idx])
        obj_labels = label_image(cands, obj_idx, (H, W), whole_on_top=True)
        part_labels = label_image(cands, part_idx, (H, W))
        return ViewFeatures(
            object_features=paint(cell_labels(obj_labels, stride), obj_emb),
            part_features=paint(cell_labels(part_labels, stride), part_emb),
            dense_features=self.dense(rgb, (H // stride, W // stride)),
            object_masks=obj_labels, part_masks=part_labels,
            n_objects=len(obj_idx), n_parts=len(part_idx))
