"""inhand.runtime: the Plant protocol over a transport, so a controller can drive a plant in
another process.

- :mod:`~inhand.runtime.messages`: versioned request / reply / observation / command messages.
- :mod:`~inhand.runtime.codec`: bytes on the wire (JSON header + raw little-endian arrays),
  strict decoding.
- :mod:`~inhand.runtime.transport`: request/reply channels, ``inproc`` and ``zenoh`` (loopback
  only, no scouting).
- :mod:`~inhand.runtime.plant_server`: a server owning a Plant, with a watchdog hold.
- :mod:`~inhand.runtime.remote_plant`: :class:`RemotePlant`, the Plant protocol over a channel.
- :mod:`~inhand.runtime.streams`: publish/subscribe buses, ``inproc`` and ``zenoh``.
- :mod:`~inhand.runtime.node` / :mod:`~inhand.runtime.node_config`: a named fixed-period node
  with heartbeats, stream staleness limits and a safe hold on a fault.
- :mod:`~inhand.runtime.latency`: latency, jitter and loss injection on channels and streams.
- :mod:`~inhand.runtime.network`: the network file: bind address, TLS, authentication, allowed
  peers, zenoh access control.
- :mod:`~inhand.runtime.plant_host`: :func:`open_plant_host`, an experiment's plant ``local``,
  ``inproc`` or in a spawned process over ``zenoh`` (:mod:`~inhand.runtime.plant_process`), its
  truth for the driver only (:mod:`~inhand.runtime.hosted_plant`), the link's timing
  (:mod:`~inhand.runtime.link_timing`).
"""
