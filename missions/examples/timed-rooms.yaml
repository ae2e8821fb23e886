# The containers at work: plan the rooms while detection switches on (concurrence), then
# inspect the listed rooms (for_each), each within a deadline (timeout) and with a second
# try when the inspection aborts (retry).
#   cargo run --release -- run missions/examples/timed-rooms.yaml
version: 1
name: TIMED_ROOMS
description: Inspect rooms 1, 2 and 3, each within two minutes, trying each twice.

userdata:
  room_ids: [1, 2, 3]

outcomes: [succeeded, failed]
initial: PREPARE
states:
  PREPARE:
    concurrence:
      outcomes: [ready, failed]
      children:
        PLAN: {behavior: AnalyzeMap}
        DETECT: {behavior: DetectionOn}
      outcome_map:
        - {outcome: ready, all: {PLAN: succeeded, DETECT: succeeded}}
        - {outcome: failed, any: {PLAN: aborted, DETECT: aborted}}
      default_outcome: failed
    transitions: {ready: EACH_ROOM, failed: failed}

  EACH_ROOM:
    for_each:
      items: room_ids
      item: current_room
      # A room that cannot be inspected in time is skipped; the loop goes on.
      continue_on: [succeeded, aborted, timed_out]
      body:
        timeout:
          seconds: 120
          body:
            retry:
              attempts: 2
              retry_on: [aborted]
              body: {behavior: InspectRoom, params: {step_m: 1.5}}
    transitions: {succeeded: DETECTION_OFF}

  DETECTION_OFF:
    behavior: DetectionOff
    transitions: {succeeded: succeeded, aborted: failed}
