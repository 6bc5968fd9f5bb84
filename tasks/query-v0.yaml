# The offline-map query benchmark (paper, Table I): 85 queries over the committed scenes 1-5,
# 15 semantic / 42 instance / 28 demand (the paper's 17.65 / 49.41 / 32.94 %), per scene as many
# as the paper's Table I (14 / 19 / 17 / 17 / 18). Queries are about the survey placement (the
# scene as the offline map saw it). Materialised by `openin-bench query generate query-v0`.
name: query-v0
version: 0
seed: 2024
scenes:
  - {scene: scene_1, semantic: 3, instance: 7, demand: 4}
  - {scene: scene_2, semantic: 3, instance: 10, demand: 6}
  - {scene: scene_3, semantic: 3, instance: 8, demand: 6}
  - {scene: scene_4, semantic: 3, instance: 8, demand: 6}
  - {scene: scene_5, semantic: 3, instance: 9, demand: 6}
# of the instance queries; image queries show one target instance (studio picture)
modality_mix: {text: 0.6, image: 0.2, both: 0.2}
# of the instance queries with text: "the white cup" (colour) or "the cup on the desk" (carrier)
instance_forms: {color: 0.5, carrier: 0.5}
camera: {width: 320, height: 240}
detector: {params: {}}  # DetectorNoise defaults
success_radius: 0.25  # metres (DESIGN.md section 4, "Query SR")
bootstrap: {resamples: 1000, seed: 0, level: 0.95}
