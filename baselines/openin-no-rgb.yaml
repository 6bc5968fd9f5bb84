# Table III (w/o RGB): target determination without sim_rgb.
agent: openin
params: {criteria: [text, vlm]}
