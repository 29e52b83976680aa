<?xml version="1.0" encoding="UTF-8" ?>
<!-- Cyclone DDS on the loopback interface only, for the tests and for
     several robot processes on one machine: no multicast, the one unicast
     peer 127.0.0.1, and participant indices for up to 100 participants (one
     per robot node; Cyclone's default of 9 would refuse the tenth). Select
     it with CYCLONEDDS_URI=file://<path>/comm/loopback.xml. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="127.0.0.1"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>100</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
