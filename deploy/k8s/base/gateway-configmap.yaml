# The nginx configuration of the gateway: deploy/nginx/mugl.conf.template,
# byte for byte (tests/deploy/static_test.sh checks it; after editing the
# template, run: node tests/deploy/validate.mjs --write-gateway-configmap).
apiVersion: v1
kind: ConfigMap
metadata:
  name: mugl-gateway-nginx
  labels:
    app.kubernetes.io/name: mugl-gateway
data:
  mugl.conf.template: |
    # nginx in front of mugl-server replicas: an L7 (HTTP/2, gRPC-aware) load
    # balancer. Every gRPC call is balanced on its own (nginx opens or reuses one
    # upstream connection per call in flight), so one long-lived client connection
    # is spread over all replicas.
    #
    # One file for every use; it is an http-context file, rendered by envsubst
    # with exactly these variables:
    #   MUGL_LISTEN            what to listen on: "8080", "127.0.0.1:18080"
    #   MUGL_UPSTREAM_SERVERS  the replicas, as upstream "server" directives:
    #                            compose: "server mugl:50051 resolve;"
    #                            test:    "server 127.0.0.1:40001; server ..."
    #   MUGL_RESOLVER          a "resolver" directive for "resolve" servers (nginx
    #                          1.27.3 or later re-resolves the name, so scaled
    #                          replicas join and leave), or empty
    # Users of it:
    #   deploy/compose/compose.yaml      the nginx image renders
    #                                    /etc/nginx/templates/*.template
    #   deploy/k8s/base/gateway.yaml     the same text in a ConfigMap (a test
    #                                    checks that it is byte for byte this file)
    #   tests/deploy/replicas_test.sh    Debian's nginx on loopback
    #
    # What clients see:
    #   - Generate, ListActions, GetModelInfo, grpc.health.v1 and reflection are
    #     passed to a replica. All of them are idempotent, so a call whose replica
    #     refuses the connection or fails before answering is passed to the next
    #     replica (grpc_next_upstream), invisibly to the client.
    #   - A call cut after its replica started answering (the replica died
    #     mid-stream) fails; clients retry it (the proto: motion i of a request
    #     is a function of the request alone, so a retry returns the same motions).
    #   - No replica reachable: UNAVAILABLE (grpc-status 14), as gRPC clients
    #     expect, instead of a bare HTTP 502.
    #   - mugl.v1.ModelAdmin is not served here (it listens on its own port on
    #     each replica): UNIMPLEMENTED.

    upstream mugl_grpc {
        zone mugl_grpc 256k;
        ${MUGL_UPSTREAM_SERVERS}
        # Idle upstream connections kept for reuse, per worker.
        keepalive 64;
        keepalive_requests 100000;
        keepalive_timeout 120s;
    }

    ${MUGL_RESOLVER}

    log_format mugl_grpc '$remote_addr [$time_local] "$request" $status '
                         'grpc_status=$upstream_trailer_grpc_status '
                         'upstream=$upstream_addr upstream_status=$upstream_status '
                         'request_time=$request_time';

    server {
        listen ${MUGL_LISTEN} http2;
        access_log /dev/stdout mugl_grpc;

        # Long-lived client connections: many calls each.
        keepalive_requests 100000;
        keepalive_timeout 300s;
        http2_max_concurrent_streams 256;
        # Requests are small (the server refuses more than 64 KiB).
        client_max_body_size 64k;

        # A stream may be quiet while its motions are queued: up to the server's
        # --drain_timeout_s plus a long batch.
        grpc_read_timeout 120s;
        grpc_send_timeout 120s;
        grpc_connect_timeout 2s;
        grpc_next_upstream error timeout non_idempotent;
        grpc_next_upstream_tries 3;
        grpc_next_upstream_timeout 10s;
        grpc_socket_keepalive on;

        location /mugl.v1.ModelAdmin/ {
            default_type application/grpc;
            add_header grpc-status 12 always;
            add_header grpc-message "ModelAdmin%20is%20not%20served%20through%20the%20load%20balancer" always;
            return 204;
        }

        location / {
            grpc_pass grpc://mugl_grpc;
            error_page 502 503 504 = @unavailable;
        }

        location @unavailable {
            default_type application/grpc;
            add_header grpc-status 14 always;
            add_header grpc-message "no%20mugl-server%20replica%20answered" always;
            return 204;
        }
    }
