"""The fake autopilot behind ``sitl/fake_autopilot.py``, one job per module.

- ``defs``: the MAVLink dialect and the numbers the vehicle knows (commands,
  frames, modes);
- ``log``: the protocol log;
- ``net``: the UDP socket and the seeded fault injection on whole datagrams;
- ``signing``: MAVLink 2 signing (setup and the incoming signature check);
- ``codec``: encoding and decoding MAVLink messages;
- ``store``: the JSON mirror of the stored mission (``--store``);
- ``mission_server``: the mission protocol (upload, download, clear);
- ``geo``: vector helpers and the local NED frame around home;
- ``flight``: the kinematic flight model, arming and the basic behaviours;
- ``modes``: ArduPilot / PX4 flight modes;
- ``mission_runner``: flying the stored mission;
- ``commands``: COMMAND_LONG / COMMAND_INT / SET_MODE;
- ``telemetry``: heartbeat and the position / status streams;
- ``vehicle``: the object that owns the pieces, dispatches messages and runs
  the main loop.
"""
