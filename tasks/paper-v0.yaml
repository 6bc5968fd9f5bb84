# Mirrors the paper's long-sequence experiment (Table II): scenes 2-5 with 7 / 5 / 6 / 5
# sequences of 4-5 goals, same-category distractors, objects relocated before navigation.
name: paper-v0
version: 1  # 1: object-centric goal images, detector noise v2, per-home floors, opaque episode tokens, any-angle SPL geodesic
seed: 2024
scenes:
  - {scene: scene_2, sequences: 7}
  - {scene: scene_3, sequences: 5}
  - {scene: scene_4, sequences: 6}
  - {scene: scene_5, sequences: 5}
goals_per_sequence: [4, 5]
instruction_mix: {semantic: 0.2, instance: 0.5, demand: 0.3}
modality_mix: {text: 0.6, image: 0.2, both: 0.2}
relocation: {move_prob: 0.6, same_room_prob: 0.7, remove_prob: 0.05, added: [0, 2]}
camera: {width: 320, height: 240}
max_steps_per_goal: 500
instruction_grammar: 1  # "Where is a keys?": these episodes and their results predate grammar 2
goal_sampling: 1  # a kind per candidate: these episodes and their results predate sampling 2
success_distance: 1.0
