<?xml version="1.0" encoding="UTF-8" ?>
<!-- One host: loopback only, unicast discovery (no multicast), large datagrams on lo, room for 32
     participants. Bulk data goes through the project's shared-memory rings, not through this. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo" multicast="false"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
      <FragmentSize>62000B</FragmentSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
    <Sizing>
      <!-- Smaller receive buffers than the 1 MiB default: each is allocated whole and touched message
           by message, so a 1 MiB buffer grows a service's resident memory for minutes. Our DDS messages
           are small (bulk data is in shared memory); see docs/results/reliability.md. -->
      <ReceiveBufferSize>128KiB</ReceiveBufferSize>
      <ReceiveBufferChunkSize>64KiB</ReceiveBufferChunkSize>
    </Sizing>
    <Internal>
      <SocketReceiveBufferSize min="4MiB"/>
      <Watermarks>
        <WhcHigh>8MiB</WhcHigh>
      </Watermarks>
    </Internal>
  </Domain>
</CycloneDDS>
