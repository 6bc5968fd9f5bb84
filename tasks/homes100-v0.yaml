# A large suite over generated homes (issue 10): 100 homes drawn by the default generator
# (scenes/generator.yaml's params, those of scene_1..5) from seeds 9001-9100, outside the
# committed homes' seeds 11-15, 3 sequences of 4-5 goals each, with paper-v0's instruction and
# modality mixes, relocation and camera. Its episodes are not committed: they are a pure function
# of this file and the generator, made on first use into $OPENIN_CACHE (README, "Suites over
# generated homes"). A seed the generator cannot make a usable home from is skipped, not replaced.
name: homes100-v0
version: 1
seed: 2025  # arbitrary, fixed
homes: {generator: default, seeds: 9001-9100, sequences: 3}
goals_per_sequence: [4, 5]
instruction_mix: {semantic: 0.2, instance: 0.5, demand: 0.3}
modality_mix: {text: 0.6, image: 0.2, both: 0.2}
relocation: {move_prob: 0.6, same_room_prob: 0.7, remove_prob: 0.05, added: [0, 2]}
camera: {width: 320, height: 240}
max_steps_per_goal: 500
instruction_grammar: 2
success_distance: 1.0
