agent: random
params:
  stop_prob: 0.01
