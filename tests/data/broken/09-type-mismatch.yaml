# expect: 9:3 is a
version: 1
outcomes: [succeeded, failed]
initial: A
states:
  A:
    behavior: AnalyzeMap
    transitions: {succeeded: B, aborted: failed}
  B:
    behavior: GoToNextUnprocessedRoom
    remap: {current_room: rooms}
    transitions: {succeeded: succeeded, no_rooms_left: succeeded, aborted: failed}
