# `do: cancel_state` in a scenario: the soft cancel of the first inspection takes the mission
# to its return (tests/e2e/soft_cancel.rs).
version: 1
mission: ../../../missions/examples/return-on-cancel.yaml
scenario: ../../../missions/tests/scenarios/three-rooms.yaml
cases:
  - name: a cancel during the first inspection returns the robot
    scenario:
      extends: ../../../missions/tests/scenarios/three-rooms.yaml
      interventions: [{do: cancel_state, on_enter: ROOMS/INSPECT, after_s: 1}]
    expect:
      outcome: cancelled
      entered: [ROOMS/INSPECT, RETURN_CANCELLED]
      not_entered: [RETURN]
  - name: a hard stop does not
    scenario:
      extends: ../../../missions/tests/scenarios/three-rooms.yaml
      interventions: [{do: preempt, on_enter: ROOMS/INSPECT, after_s: 1}]
    expect:
      outcome: preempted
      not_entered: [RETURN, RETURN_CANCELLED]
