"""Detectors for real images: open-vocabulary models behind :class:`strive.protocols.Detector`.

:class:`~strive.detect.hf.GroundingDINODetector` and :class:`~strive.detect.hf.OWLv2Detector`
run Hugging Face ``transformers`` models (``pip install 'strive[detect]'``); masks come from
SAM (:class:`~strive.detect.hf.SamMasker`) or from depth-consistent box filling
(:func:`~strive.detect.masks.box_to_mask`). Detector phrases become categories through
:mod:`strive.core.labels`. YOLO-World (``ultralytics``) is not wrapped: its text encoder and
weights are fetched at run time, which the tests cannot do without downloads.

Nothing heavy is imported until a detector is made.
"""

from __future__ import annotations

from typing import Any, Literal, get_args

from strive.core.checks import check_option

__all__ = ["DETECTOR_NAMES", "DetectorName", "make_detector"]

DetectorName = Literal["grounding-dino", "owlv2"]
DETECTOR_NAMES: tuple[DetectorName, ...] = get_args(DetectorName)


def make_detector(
    name: str, *, model: str | None = None, device: str = "auto", **kwargs: Any
) -> Any:
    """A detector by name, with weights from ``model`` (a model id or a local folder).

    Defaults: the detector's ``default_model`` (``IDEA-Research/grounding-dino-tiny``,
    ``google/owlv2-base-patch16-ensemble``).
    ``kwargs`` go to the detector (thresholds, ``batch_size``, ``masker`` ...).
    """
    check_option(name, "detector", DETECTOR_NAMES)
    from strive.detect.hf import GroundingDINODetector, OWLv2Detector

    family = GroundingDINODetector if name == "grounding-dino" else OWLv2Detector
    return family.from_pretrained(model or None, device=device, **kwargs)
