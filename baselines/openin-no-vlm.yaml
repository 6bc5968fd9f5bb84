# Table III (w/o GPT-4o): target determination without sim_vlm.
agent: openin
params: {criteria: [text, rgb]}
