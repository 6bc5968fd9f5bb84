"""The ``conceptgraphs-like`` comparison map (paper, Table I: "Conceptgraph").

ConceptGraphs (Gu et al. 2024; github.com/concept-graphs/concept-graphs, read at commit
5c4da70) answers a text query over its object map in
``conceptgraph/scripts/visualize_cfslam_results.py``, ``color_by_clip_sim``: the whole query
string is CLIP-text-encoded and normalised, its cosine similarity to every object's fused
``clip_ft`` is computed (``F.cosine_similarity``), and the object with the highest score
(``torch.argmax`` of the softmax) is the answer. There is no parsing of the query and no
use of object relations in that retrieval. Each object's one summary caption comes from the
LLM's summary of its captions (``conceptgraph/scenegraph/build_scenegraph_cfslam.py``,
``object_tag``).

Here, honestly to that method: the same fused instances as the CRSG (``maps.instances``,
itself a ConceptGraphs re-implementation), each with one fused feature, T_F (SBERT of the
captions, count-weighted; our front end has no CLIP image features, and the paper's
instances carry SBERT text features), and one summary caption, the most frequent one. A
query returns the instance whose T_F is most similar to the SBERT embedding of the whole
query text (after describing an image query, ``maps.query.query_text``, as every map does).

Where it differs from the ``crsg`` map (``maps.query.CRSGMap``): no carrier layer and no
instruction parsing, so every instance, furniture included, is a candidate and the whole
sentence is matched: "the cup on the table" can answer the table, and a named carrier
cannot tell two alike cups apart. No colour term either: colour counts only as far as
SBERT weighs the colour word in the sentence. Where it differs from ``vlmap-like``: 3D
instances (small objects under furniture are kept) and open-vocabulary text matching.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from openin_bench.llm.protocol import LanguageModel
from openin_bench.maps.instances import Instance
from openin_bench.maps.query import Query, QueryAnswer, query_text
from openin_bench.perception.sbert import TextEncoder, cosines, get_encoder


class ConceptGraphsLike:
    """Fused instances queried by whole-text similarity to their fused feature."""

    name = "conceptgraphs-like"

    def __init__(self, instances: Sequence[Instance], llm: LanguageModel, encoder: TextEncoder | None = None) -> None:
        if not instances:
            raise ValueError("conceptgraphs-like: the survey fused into no instance")
        self.instances = tuple(instances)
        self.llm = llm
        self.encoder = encoder or get_encoder()
        self.features = np.stack([i.text_feature for i in self.instances]).astype(np.float32)
        self.summary = {i.id: i.caption for i in self.instances}
        """One caption per object: the most frequent (ConceptGraphs: the LLM's object_tag)."""

    def similarities(self, text: str) -> np.ndarray:
        """Cosine of every instance's feature with the SBERT embedding of ``text`` (both normalised)."""
        return cosines(self.features, self.encoder.encode([text])[0])

    def query(self, q: Query) -> QueryAnswer:
        text = query_text(q, self.llm)
        best = self.instances[int(np.argmax(self.similarities(text)))]  # first on ties
        return QueryAnswer(tuple(float(v) for v in best.center), best.id, text)  # type: ignore[arg-type]
