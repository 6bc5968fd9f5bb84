agent: ofm
params:
  threshold: 0.55
