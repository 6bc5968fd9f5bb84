agent: openin
params: {}
