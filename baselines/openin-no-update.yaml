# Fig. 5 (Ours-w/o-update): every goal starts from the initial CRSG.
agent: openin
params: {persist_graph: false}
