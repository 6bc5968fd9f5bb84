# Generator parameters and seeds of the committed homes (stand-ins for the paper's 5 Gibson
# scenes). `openin-bench scenes regenerate` rewrites scenes/scene_*.json from this file.
params:
  extent_x: [9.0, 14.0]
  extent_y: [7.0, 11.0]
  rooms: [5, 8]
  min_room_side: 2.7
  small_objects: [22, 30]
  min_distractor_pairs: 3
  min_carriers: 8
scenes:
  scene_1: 11
  scene_2: 12
  scene_3: 13
  scene_4: 14
  scene_5: 15
