# expect: malformed.yaml
# message: line 5, column 7
missionplan: 1
start: [0, 0, 0
ground: 0
