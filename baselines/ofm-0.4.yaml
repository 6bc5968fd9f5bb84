agent: ofm
params:
  threshold: 0.4
