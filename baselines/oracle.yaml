agent: oracle
params: {}
