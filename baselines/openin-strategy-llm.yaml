# Table IV (only-carriers_LLM): explore carriers in the language model's order, no candidates.
agent: openin
params: {strategy: llm}
