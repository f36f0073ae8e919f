# Envoy in front of several oldex-servers (docs/server.md, "Several servers"): gRPC on :50051,
# ring-hash load balancing on the `oldex-session` request header, so every call for one
# session goes to the same server — the one that took its lease when the session was created
# or taken over through this proxy.  Ownership is decided by leases, not by the hash: when
# servers come and go the ring moves some sessions, the server reached answers with the owner's
# address (FAILED_PRECONDITION + trailing metadata oldex-owner) and the client dials the owner
# directly (robotd and oldexctl do), so owners' advertised addresses must be reachable by
# clients.  Calls without the header (health checks, ListSessions) are spread at random.
#   envoy -c deploy/envoy/envoy.yaml
# Endpoints: the Kubernetes headless Service of deploy/k8s/oldex-replicated.yaml; elsewhere
# list the servers under load_assignment.
static_resources:
  listeners:
    - name: grpc
      address:
        socket_address: {address: 0.0.0.0, port_value: 50051}
      filter_chains:
        - filters:
            - name: envoy.filters.network.http_connection_manager
              typed_config:
                "@type": type.googleapis.com/envoy.extensions.filters.network.http_connection_manager.v3.HttpConnectionManager
                stat_prefix: oldex
                codec_type: HTTP2
                route_config:
                  name: oldex
                  virtual_hosts:
                    - name: oldex
                      domains: ["*"]
                      routes:
                        - match: {prefix: "/"}
                          route:
                            cluster: oldex-servers
                            # Streams (RobotLink.Connect, StreamTrain, WatchEvents) live long.
                            timeout: 0s
                            hash_policy:
                              - header: {header_name: oldex-session}
                http_filters:
                  - name: envoy.filters.http.router
                    typed_config:
                      "@type": type.googleapis.com/envoy.extensions.filters.http.router.v3.Router
  clusters:
    - name: oldex-servers
      type: STRICT_DNS
      lb_policy: RING_HASH
      ring_hash_lb_config: {minimum_ring_size: 1024}
      typed_extension_protocol_options:
        envoy.extensions.upstreams.http.v3.HttpProtocolOptions:
          "@type": type.googleapis.com/envoy.extensions.upstreams.http.v3.HttpProtocolOptions
          explicit_http_config:
            http2_protocol_options: {}
      health_checks:
        - timeout: 1s
          interval: 5s
          unhealthy_threshold: 2
          healthy_threshold: 1
          grpc_health_check: {}
      load_assignment:
        cluster_name: oldex-servers
        endpoints:
          - lb_endpoints:
              - endpoint:
                  address:
                    socket_address: {address: oldex-peers, port_value: 50051}
