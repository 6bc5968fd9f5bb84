# Table IV (only-carriers_Random): explore carriers in a random order, no candidates.
agent: openin
params: {strategy: random}
