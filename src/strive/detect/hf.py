"""Open-vocabulary detectors through Hugging Face ``transformers``: Grounding DINO and OWLv2.

Install ``pip install 'strive[detect]'`` (``torch`` and ``transformers``; see the docs for a
CUDA build of torch). Both classes implement :class:`strive.protocols.Detector`:

- text queries come from ``vocabulary`` (categories such as ``tv_monitor`` are written as
  phrases, ``"tv monitor"``); Grounding DINO gets one caption ``"chair . tv monitor ."``
  (lower case, each phrase ended by a dot, as the model was trained), OWLv2 one query per
  phrase;
- images go through the model's own processor (resize, normalisation, and OWLv2's padding to
  a square at the bottom and right); boxes come back in pixels of the original frame —
  Grounding DINO's are relative to the image, OWLv2's to the padded square, which
  :meth:`OWLv2Detector.detect` accounts for;
- each box gets the query with the highest score (Grounding DINO: the maximum over the
  query's tokens), is kept when that score reaches ``box_threshold`` (and, for Grounding
  DINO, some token of it reaches ``text_threshold``), and its phrase is mapped to a category
  by the label table (``"potted plant"`` -> ``plant``);
- masks come from a SAM model when ``masker`` is given, else by depth-consistent box filling
  (:func:`strive.detect.masks.box_to_mask`);
- ``device="auto"`` picks CUDA, then Apple MPS, then the CPU; :meth:`detect_batch` runs
  several frames through the model at once.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import Any, ClassVar, Self

import numpy as np
from numpy.typing import NDArray

from strive.core.checks import check_in_range, check_int
from strive.core.errors import InputError, MissingDependencyError
from strive.core.labels import LabelTable, default_label_table
from strive.core.observation import Observation
from strive.detect.masks import box_to_mask
from strive.protocols import Detection

__all__ = [
    "GroundingDINODetector",
    "OWLv2Detector",
    "SamMasker",
    "pick_device",
    "query_phrases",
]

logger = logging.getLogger(__name__)


def _torch() -> Any:
    try:
        import torch
        import transformers  # noqa: F401
    except ImportError:
        raise MissingDependencyError(
            "open-vocabulary detectors need torch and transformers: pip install 'strive[detect]'"
        ) from None
    return torch


def pick_device(device: str = "auto") -> str:
    """``"auto"``: ``cuda`` when available, then ``mps``, else ``cpu``; anything else as given."""
    torch = _torch()
    if device != "auto":
        if device.startswith("cuda") and not torch.cuda.is_available():
            raise InputError(f"device {device!r} asked for, but torch sees no CUDA device")
        return device
    if torch.cuda.is_available():
        return "cuda"
    mps = getattr(torch.backends, "mps", None)
    if mps is not None and mps.is_available():
        return "mps"
    return "cpu"


def query_phrases(vocabulary: Sequence[str]) -> list[str]:
    """Text queries for ``vocabulary``: lower case, ``_`` as spaces, duplicates dropped.

    >>> query_phrases(["tv_monitor", "Chair", "chair"])
    ['tv monitor', 'chair']
    """
    out: list[str] = []
    for v in vocabulary:
        if not isinstance(v, str) or not v.strip():
            raise InputError(f"vocabulary entries must be non-empty strings; got {v!r}")
        p = " ".join(v.replace("_", " ").lower().split())
        if p not in out:
            out.append(p)
    return out


class SamMasker:
    """Box-prompted masks from a ``transformers`` SAM model (``SamModel`` + ``SamProcessor``)."""

    def __init__(self, model: Any, processor: Any, *, device: str = "auto") -> None:
        torch = _torch()
        self.device = pick_device(device)
        self.model = model.to(self.device).eval()
        self.processor = processor
        self._torch = torch

    @classmethod
    def from_pretrained(
        cls, name: str = "facebook/sam-vit-base", *, device: str = "auto"
    ) -> SamMasker:
        """Load weights by model id or local folder."""
        _torch()
        from transformers import SamModel, SamProcessor

        return cls(
            SamModel.from_pretrained(name), SamProcessor.from_pretrained(name), device=device
        )

    def masks(self, rgb: NDArray[np.uint8], boxes: NDArray[np.float64]) -> NDArray[np.bool_]:
        """``(N, H, W)`` masks for ``(N, 4)`` pixel boxes ``x0, y0, x1, y1``."""
        h, w = rgb.shape[:2]
        if boxes.shape[0] == 0:
            return np.zeros((0, h, w), dtype=bool)
        inputs = self.processor(images=rgb, input_boxes=[boxes.tolist()], return_tensors="pt").to(
            self.device
        )
        with self._torch.inference_mode():
            out = self.model(**inputs, multimask_output=False)
        masks = self.processor.post_process_masks(
            out.pred_masks.cpu(),
            inputs["original_sizes"].cpu(),
            inputs["reshaped_input_sizes"].cpu(),
        )[0]
        return np.asarray(masks[:, 0].numpy(), dtype=bool)


class _Base:
    """Shared pre- and post-processing of the two detector families."""

    #: The model id :meth:`from_pretrained` loads when given none.
    default_model: ClassVar[str]
    #: Names of the ``transformers`` classes of the model and of its processor.
    _transformers_classes: ClassVar[tuple[str, str]]

    def __init__(
        self,
        model: Any,
        processor: Any,
        *,
        device: str = "auto",
        box_threshold: float = 0.3,
        batch_size: int = 4,
        labels: LabelTable | None = None,
        masker: SamMasker | None = None,
        min_mask_pixels: int = 20,
    ) -> None:
        self._torch = _torch()
        self.device = pick_device(device)
        self.model = model.to(self.device).eval()
        self.processor = processor
        self.box_threshold = check_in_range(box_threshold, "box_threshold", 0.0, 1.0)
        self.batch_size = check_int(batch_size, "batch_size", minimum=1)
        self.labels = labels if labels is not None else default_label_table()
        self.masker = masker
        self.min_mask_pixels = check_int(min_mask_pixels, "min_mask_pixels", minimum=1)

    @classmethod
    def from_pretrained(cls, name: str | None = None, **kwargs: Any) -> Self:
        """Load weights by model id or local folder (downloads on first use).

        ``name`` defaults to :attr:`default_model`; ``kwargs`` go to the constructor.
        """
        _torch()
        import transformers

        model_class, processor_class = (getattr(transformers, c) for c in cls._transformers_classes)
        name = cls.default_model if name is None else name
        return cls(
            model_class.from_pretrained(name), processor_class.from_pretrained(name), **kwargs
        )

    def detect(self, observation: Observation, *, vocabulary: Sequence[str]) -> list[Detection]:
        """Detections of ``vocabulary`` in one frame, highest score first."""
        return self.detect_batch([observation], vocabulary=vocabulary)[0]

    def detect_batch(
        self, observations: Sequence[Observation], *, vocabulary: Sequence[str]
    ) -> list[list[Detection]]:
        """Detections per frame, running ``batch_size`` frames through the model at once."""
        phrases = query_phrases(vocabulary)
        if not phrases:
            raise InputError(
                "vocabulary must name at least one class for an open-vocabulary detector"
            )
        out: list[list[Detection]] = []
        for i in range(0, len(observations), self.batch_size):
            chunk = list(observations[i : i + self.batch_size])
            raw = self._boxes([o.rgb for o in chunk], phrases)
            for obs, (boxes, scores, qidx) in zip(chunk, raw, strict=True):
                out.append(self._detections(obs, boxes, scores, qidx, phrases))
        return out

    def _boxes(
        self, images: list[NDArray[np.uint8]], phrases: list[str]
    ) -> list[tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]]:
        raise NotImplementedError  # pragma: no cover

    def _detections(
        self,
        obs: Observation,
        boxes: NDArray[np.float64],
        scores: NDArray[np.float64],
        qidx: NDArray[np.int64],
        phrases: list[str],
    ) -> list[Detection]:
        h, w = obs.shape
        order = np.argsort(-scores, kind="stable")
        boxes = boxes[order]
        boxes[:, [0, 2]] = np.clip(boxes[:, [0, 2]], 0, w)
        boxes[:, [1, 3]] = np.clip(boxes[:, [1, 3]], 0, h)
        keep = (boxes[:, 2] - boxes[:, 0] >= 1) & (boxes[:, 3] - boxes[:, 1] >= 1)
        order, boxes = order[keep], boxes[keep]
        sam = self.masker.masks(obs.rgb, boxes) if self.masker is not None and len(boxes) else None
        dets: list[Detection] = []
        for k, (i, b) in enumerate(zip(order, boxes, strict=True)):
            if sam is not None:
                mask = sam[k] & box_to_mask(b, None, shape=(h, w))
            else:
                mask = box_to_mask(b, obs.depth, shape=(h, w))
            if int(mask.sum()) < self.min_mask_pixels:
                continue
            dets.append(
                Detection(
                    mask=mask,
                    label=self.labels.canonical(phrases[int(qidx[i])]),
                    confidence=float(np.clip(scores[i], 0.0, 1.0)),
                )
            )
        return dets


class GroundingDINODetector(_Base):
    """Grounding DINO (``GroundingDinoForObjectDetection``) as a :class:`~strive.protocols.Detector`.

    Parameters
    ----------
    model, processor
        A ``GroundingDinoForObjectDetection`` and its ``GroundingDinoProcessor`` (fast tokenizer).
    device : str
        ``"auto"``, ``"cpu"``, ``"cuda"``, ``"cuda:1"`` ...
    box_threshold, text_threshold : float
        Minimum box score and minimum token score (0.3 and 0.25).
    batch_size : int
        Frames per forward pass in :meth:`detect_batch`.
    labels : LabelTable, optional
        Phrase -> category table.
    masker : SamMasker, optional
        Masks from SAM instead of depth-consistent box filling.
    """

    default_model = "IDEA-Research/grounding-dino-tiny"
    _transformers_classes = ("AutoModelForZeroShotObjectDetection", "AutoProcessor")

    def __init__(
        self, model: Any, processor: Any, *, text_threshold: float = 0.25, **kwargs: Any
    ) -> None:
        super().__init__(model, processor, **kwargs)
        self.text_threshold = check_in_range(text_threshold, "text_threshold", 0.0, 1.0)

    @staticmethod
    def caption(phrases: Sequence[str]) -> str:
        """The caption the model reads: ``"chair . tv monitor ."``."""
        return " . ".join(phrases) + " ."

    def _spans(self, caption: str, phrases: list[str]) -> list[list[int]]:
        enc = self.processor.tokenizer(caption, return_offsets_mapping=True)
        offsets = enc["offset_mapping"]
        spans: list[list[int]] = []
        pos = 0
        for p in phrases:
            start = caption.index(p, pos)
            end = start + len(p)
            pos = end
            toks = [t for t, (a, b) in enumerate(offsets) if b > a and a >= start and b <= end]
            spans.append(toks)
        return spans

    def _boxes(
        self, images: list[NDArray[np.uint8]], phrases: list[str]
    ) -> list[tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]]:
        torch = self._torch
        caption = self.caption(phrases)
        spans = self._spans(caption, phrases)
        inputs = self.processor(
            images=images, text=[caption] * len(images), return_tensors="pt"
        ).to(self.device)
        with torch.inference_mode():
            out = self.model(**inputs)
        probs = torch.sigmoid(out.logits).float().cpu().numpy()  # (B, Q, T)
        pred = out.pred_boxes.float().cpu().numpy()  # (B, Q, 4) cx, cy, w, h relative to the image
        results = []
        for b, img in enumerate(images):
            h, w = img.shape[:2]
            per_query = np.stack(
                [probs[b][:, s].max(axis=1) if s else np.zeros(probs.shape[1]) for s in spans],
                axis=1,
            )  # (Q, len(phrases))
            qidx = per_query.argmax(axis=1)
            score = per_query.max(axis=1)
            keep = (probs[b].max(axis=1) >= self.box_threshold) & (score >= self.text_threshold)
            keep &= score >= self.box_threshold
            boxes = _cxcywh_to_xyxy(pred[b][keep], w, h)
            results.append((boxes, score[keep].astype(np.float64), qidx[keep].astype(np.int64)))
        return results


class OWLv2Detector(_Base):
    """OWLv2 (``Owlv2ForObjectDetection``) as a :class:`~strive.protocols.Detector`.

    Parameters are those of :class:`GroundingDINODetector` without ``text_threshold``
    (``box_threshold`` defaults to 0.2 here).
    """

    default_model = "google/owlv2-base-patch16-ensemble"
    _transformers_classes = ("Owlv2ForObjectDetection", "Owlv2Processor")

    def __init__(
        self, model: Any, processor: Any, *, box_threshold: float = 0.2, **kwargs: Any
    ) -> None:
        super().__init__(model, processor, box_threshold=box_threshold, **kwargs)

    def _boxes(
        self, images: list[NDArray[np.uint8]], phrases: list[str]
    ) -> list[tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]]:
        torch = self._torch
        inputs = self.processor(
            text=[phrases] * len(images), images=images, return_tensors="pt"
        ).to(self.device)
        with torch.inference_mode():
            out = self.model(**inputs)
        probs = torch.sigmoid(out.logits).float().cpu().numpy()  # (B, Q, n_phrases)
        pred = out.pred_boxes.float().cpu().numpy()  # relative to the padded square
        results = []
        for b, img in enumerate(images):
            h, w = img.shape[:2]
            side = max(h, w)  # OWLv2 pads bottom and right to a square before resizing
            qidx = probs[b].argmax(axis=1)
            score = probs[b].max(axis=1)
            keep = score >= self.box_threshold
            boxes = _cxcywh_to_xyxy(pred[b][keep], side, side)
            results.append((boxes, score[keep].astype(np.float64), qidx[keep].astype(np.int64)))
        return results


def _cxcywh_to_xyxy(boxes: NDArray[Any], scale_w: float, scale_h: float) -> NDArray[np.float64]:
    b = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    cx, cy, bw, bh = b[:, 0] * scale_w, b[:, 1] * scale_h, b[:, 2] * scale_w, b[:, 3] * scale_h
    return np.stack([cx - bw / 2, cy - bh / 2, cx + bw / 2, cy + bh / 2], axis=1)
