# Tests of missions/examples/fetch-tool.yaml on the default building.
version: 1
mission: ../examples/fetch-tool.yaml
scenario: scenarios/default-building.yaml
cases:
  - name: the mop is mounted
    expect: {outcome: succeeded, userdata: {tool: mop}, max_sim_time_s: 120}

  - name: the wagon has no mop
    scenario:
      extends: scenarios/default-building.yaml
      wagon: {x: 0.8, y: 6.75, tools: [vacuum]}
    expect: {outcome: failed}

  - name: the wagon cannot be reached
    scenario:
      extends: scenarios/default-building.yaml
      navigate: [{purpose: tool_wagon, reply: fail, error: unreachable}]
    expect: {outcome: failed}

  - name: the tool change hangs and is preempted
    scenario:
      extends: scenarios/default-building.yaml
      change_tool: [{reply: hang}]
      interventions: [{do: preempt, on_enter: CHANGE_TOOL, after_s: 120}]
    expect: {outcome: preempted}
