# Item 9: a Fast DDS discovery server started first (and so stopped last), every node pointed at
# it with ROS_DISCOVERY_SERVER. Debian's fastdds-tools binary, not the python `fastdds` wrapper,
# so the launcher supervises the server's own pid.
launch:
- arg:
    name: discovery_server
    default: "true"
- arg:
    name: ds_port
    default: "11811"
- executable:
    cmd: "fast-discovery-server -i 0 -l 127.0.0.1 -p $(var ds_port)"
    name: discovery_server
    output: screen
    if: "$(var discovery_server)"
- set_env:
    name: ROS_DISCOVERY_SERVER
    value: "127.0.0.1:$(var ds_port)"
    if: "$(var discovery_server)"
- node:
    exec: ddc_example_talker
    name: talker_a
    args: "--activate"
