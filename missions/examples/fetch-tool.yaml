# Drive to the tool wagon at a known place and mount the mop.
#   cargo run --release -- run missions/examples/fetch-tool.yaml
version: 1
name: FETCH_TOOL
outcomes: [succeeded, failed]
initial: CHANGE_TOOL
states:
  CHANGE_TOOL:
    behavior: ChangeTool
    params: {tool: mop, wagon: [0.8, 6.75]}
    transitions: {succeeded: succeeded, aborted: failed}
