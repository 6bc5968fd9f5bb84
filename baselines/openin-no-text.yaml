# Table III (w/o text): target determination without sim_sbert.
agent: openin
params: {criteria: [vlm, rgb]}
