# The built-in default building (16 rooms), the robot where the default world starts it, the tool wagon where
# missions/examples/fetch-tool.yaml expects it.
version: 1
map: {file: ../../maps/default-building.yaml}
start: [20.5, 11.5, 0.0]
wagon: {x: 0.8, y: 6.75, tools: [vacuum, mop]}
speed_m_s: 0.5
tool_change_s: 20
