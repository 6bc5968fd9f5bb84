agent: vlfm
params: {}
