<?xml version="1.0" encoding="UTF-8"?>
<!--
  Loopback-only Fast DDS profile of the freefall rig (ROS_LOCALHOST_ONLY alone still binds a socket to the
  external address). Every participant uses a single UDPv4 transport whitelisted to 127.0.0.1
  and no built-in transports (no shared memory, no other interfaces): no DDS traffic leaves this machine.

  Not shared memory, though Fast DDS takes it by default and it is faster: beside UDP it carried the data between
  the rig's processes, the transport floor of `freefall bench monitor` went from 60-75 to 120-160 sim s per wall s,
  and a fast rig with the monitor recording from 30-42 to 34-44 sim s per wall s over an extension (4 x 7 runs,
  alternating). But a reader that stops taking (a tool held in a debugger, a process stopped with SIGSTOP) then
  slows every writer that sends to it: Fast DDS judges its port unresponsive after healthy_check_timeout_ms (1 s)
  and from then on reopens the port for every sample, and a fast rig beside one stopped reader fell to 0.16-0.39
  of its pace (`bench monitor` measures it; on UDP 1.08-1.45: the stopped reader's socket fills and drops its
  datagrams alone). A longer timeout only moves the harm: a writer opening the port of a stopped reader waits for
  it. A rig other software is tested against must not slow down because one of that software's nodes stopped.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>freefall_loopback_udp</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <!-- Unicast discovery probes participant ports 0..N-1 on 127.0.0.1: room for many nodes per domain. -->
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <!-- Each socket may queue 4 MB of received datagrams (the system default is 208 KB, and Linux caps the
             request at net.core.rmem_max). A fast sim sends its readers 25-50 MB/s; at 208 KB a reader's socket
             overflowed whenever its receiving thread was off the CPU for 1-2 ms, and a busy two-core machine
             dropped 600 datagrams in five fast extensions and 2,400-3,000 in 3 s of a fast rig running on (each
             asked for again, at the next announcement); with 4 MB, none in either. -->
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="freefall_loopback" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>freefall_loopback_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <!-- Each participant announces itself every 0.5 s (default 3 s). With unicast discovery, endpoints a
                 process creates a second or two after it joined the domain (freefall_sim's, after it loads its
                 model) were seen by the other nodes only at the next announcement: starting a rig took 4 s instead
                 of 2. The cost: an announcement to each probed port every 0.5 s per participant, on loopback. -->
            <leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>
          </discovery_config>
          <!-- Unicast discovery on loopback only: no multicast group is joined on any interface. -->
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </defaultUnicastLocatorList>
      </rtps>
    </participant>
    <!-- A writer with samples not yet acknowledged announces its history every 20 ms (default 3 s), and a reader
         answers 1 ms after (default 5 ms): a reader asks for a lost sample while the writer still holds it
         (freefall_sim's fast mode publishes at up to 10 kHz), and a writer learns within ~22 ms that its readers
         have what it sent. The cost: an announcement and an answer per writer and reader every period while
         samples flow (at 100 Hz, against a 0.1 s period, 4 runs each alternating: the monitor 7.6 -> 8.0 % of a
         core, the sim 8.9 -> 8.9 %, the rig's client 3.9 -> 4.2 %; with 5 ms the realtime sim rose to 9.7-11.9 %
         against 8.3-8.7 % at 20 ms, two rounds alternating, as every sample then got its own announcement).
         A writer ignores a reader's request for a sample for 5 ms after sending it (default 0). That window is
         a timer per reader and sample, run by the participant's event thread: at 0 it fired after every sample,
         and a fast sim's event thread woke 8 times a tick (two readers, three samples a tick), preempting the
         ticking thread each time. At 5 ms it wakes 0.4-0.6 times a tick; the sim's CPU per tick went from 250
         to 160 us, and a fast rig running on with the monitor recording from 36 to 45 sim s per wall s (medians
         of 5 runs each, alternating; `freefall bench monitor` prints both figures). A sample lost on loopback
         is asked for at the next announcement as before; only a request that comes within 5 ms of the sending
         waits for the announcement after. -->
    <data_writer profile_name="freefall_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>20000000</nanosec></heartbeatPeriod>
        <nackSupressionDuration><sec>0</sec><nanosec>5000000</nanosec></nackSupressionDuration>
      </times>
    </data_writer>
    <!-- The command writers (the rig's client, the console, a player) announce every 2 ms: the rig's client waits
         until its commands are acknowledged before it resumes, steps or resets the sim (so that the commands sent
         before are applied first), and each such wait took 106 ms with a 0.1 s period and 27 ms with 20 ms, a
         tenth of a fast extension's wall time. A command writer has samples unacknowledged only for the ms after
         it sent one: the short period costs nothing between commands. rmw_fastrtps gives a writer the profile
         named after its topic's full name, so this holds in the root namespace (a rig in a namespace gets the
         default above); the names are freefall_common.names' command topics (a test checks them). -->
    <data_writer profile_name="/freefall/cmd/release">
      <times><heartbeatPeriod><sec>0</sec><nanosec>2000000</nanosec></heartbeatPeriod></times>
    </data_writer>
    <data_writer profile_name="/freefall/cmd/flight_condition">
      <times><heartbeatPeriod><sec>0</sec><nanosec>2000000</nanosec></heartbeatPeriod></times>
    </data_writer>
    <data_writer profile_name="/freefall/cmd/fault">
      <times><heartbeatPeriod><sec>0</sec><nanosec>2000000</nanosec></heartbeatPeriod></times>
    </data_writer>
    <data_reader profile_name="freefall_reader" is_default_profile="true">
      <times>
        <heartbeatResponseDelay><sec>0</sec><nanosec>1000000</nanosec></heartbeatResponseDelay>
      </times>
    </data_reader>
  </profiles>
</dds>
