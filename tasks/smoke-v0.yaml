# Small enough for CI: 2 scenes, 2 sequences each, 3 goals, 160x120.
name: smoke-v0
version: 1  # 1: object-centric goal images, detector noise v2, per-home floors, opaque episode tokens, any-angle SPL geodesic
seed: 7
scenes:
  - {scene: scene_1, sequences: 2}
  - {scene: scene_2, sequences: 2}
goals_per_sequence: [3, 3]
camera: {width: 160, height: 120}
max_steps_per_goal: 500
instruction_grammar: 1  # "Where is a keys?": these episodes and their results predate grammar 2
goal_sampling: 1  # a kind per candidate: these episodes and their results predate sampling 2
