"""Target determination (paper, "Target Determination Criteria"): is this carried object the target?

Three similarities between the target and an observed carried object:

- sim_sbert: SBERT cosine of the target phrase ("a <colour> <category>" from the instruction,
  or from text_1, the description of an image goal) and the same phrase of the object ("a
  <colour> <label>" from its caption; the colour only when the target names one: captions also
  name a material no instruction does, which would lower every score alike); when the
  instruction names a carrier, the lower of that and the SBERT cosine of the named carrier to
  the object's carrier label;
- sim_vlm: the language model's same-object probability (``LanguageModel.same_object``: GPT-4o
  in the paper, the offline stand-in here) of the target phrase and the object's phrase, with
  both RGB histograms when the goal has an image (an image-to-image comparison);
- sim_rgb: cosine of the paper's RGB histograms (Eq. histogram, K bins per channel) of the goal
  image's object mask and of the object's mask in the agent's frame; image goals only.

The combined criterion: every enabled component that applies must reach its own threshold
(sim_rgb applies only to image goals). The ablations of Table III switch one component off.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...llm.appearance import color_words
from ...llm.protocol import LanguageModel
from ...maps.query import target_phrase
from ...perception.histogram import histogram_similarity
from ...perception.sbert import TextEncoder, cosines

COMPONENTS = ("text", "vlm", "rgb")


@dataclass(frozen=True)
class DeterminationParams:
    """The thresholds of the combined criterion (chosen on smoke-v0's scene_1 survey: see each)."""

    sbert_min: float = 0.85
    """sim_sbert threshold. On hand-made phrases the same colour and category score 1.0; the same
    category in another colour 0.70-0.79 (red / blue / pink / orange book, grey / black keys,
    white / grey cup); a confusable category in the same colour 0.63-0.81 (blue phone / remote,
    red cup / mug); another category below 0.6. A named carrier: sofa / armchair 0.85 is below
    the 1.0 of the right kind ("a blue phone on the sofa" / "... on the armchair")."""

    vlm_min: float = 0.5
    """sim_vlm threshold: "more likely than not" on the protocol's probability scale. The
    offline stand-in halves the score of descriptions naming different colours, so a
    distractor of another colour falls below it."""

    rgb_min: float = 0.7
    """sim_rgb threshold (K = 8 bins per channel). On smoke-v0's image goals (goal-studio image
    against the object's mask in the agent's look) the true targets scored 0.81-0.96 and the
    other objects checked 0.21-0.69, except a yellow clock against a yellow mug (0.78: colour
    alone; sim_sbert rejects it)."""

    components: tuple[str, ...] = COMPONENTS
    """Which similarities the criterion uses (the ablations drop one)."""


@dataclass(frozen=True)
class Target:
    """What the agent searches: ``texts`` (target phrases, a demand's several), the named
    ``color`` and ``carrier`` (None if none) and the goal image's ``histogram`` (None for text goals)."""

    texts: tuple[str, ...]
    color: str | None = None
    carrier: str | None = None
    histogram: np.ndarray | None = None


@dataclass(frozen=True)
class Verdict:
    """The similarities computed and whether the combined criterion holds."""

    is_target: bool
    sim_sbert: float | None = None
    sim_vlm: float | None = None
    sim_rgb: float | None = None


class Determiner:
    """Applies the combined criterion; SBERT features of texts are cached by the encoder."""

    def __init__(self, llm: LanguageModel, encoder: TextEncoder, params: DeterminationParams = DeterminationParams()):
        unknown = set(params.components) - set(COMPONENTS)
        if unknown:
            raise ValueError(f"unknown determination components {sorted(unknown)}; allowed: {', '.join(COMPONENTS)}")
        self.llm = llm
        self.encoder = encoder
        self.params = params

    def sim_sbert(self, target: Target, phrase: str, carrier_label: str | None) -> float:
        feats = self.encoder.encode([phrase, *target.texts])
        sim = float(cosines(feats[1:], feats[0]).max())
        if target.carrier:
            sim = min(sim, self.encoder.similarity(target.carrier, carrier_label or ""))
        return sim

    def judge(
        self, target: Target, label: str, caption: str, histogram: np.ndarray | None, carrier_label: str | None = None
    ) -> Verdict:
        """The verdict for one observed carried object (its label and caption, mask histogram, carrier label)."""
        p = self.params
        colors = color_words(caption)
        phrase = target_phrase(label, colors[0] if target.color and colors else None)
        sims: dict[str, float] = {}
        if "text" in p.components:
            sims["sim_sbert"] = self.sim_sbert(target, phrase, carrier_label)
        if "vlm" in p.components:
            with_image = target.histogram is not None and histogram is not None
            sims["sim_vlm"] = max(
                float(
                    self.llm.same_object(
                        text, phrase, target.histogram if with_image else None, histogram if with_image else None
                    )
                )
                for text in target.texts
            )
        if "rgb" in p.components and target.histogram is not None and histogram is not None:
            sims["sim_rgb"] = histogram_similarity(target.histogram, histogram)
        thresholds = {"sim_sbert": p.sbert_min, "sim_vlm": p.vlm_min, "sim_rgb": p.rgb_min}
        ok = bool(sims) and all(v >= thresholds[k] for k, v in sims.items())
        return Verdict(ok, **sims)
