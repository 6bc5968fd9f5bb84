"""The OpenIN navigation agent (paper, Method: "Navigation Strategy for a Displaced Object",
"CRSG Adaptation"): ``policy`` (the MDP), ``determination`` (target determination),
``agent`` (the agent that runs them over the CRSG)."""
