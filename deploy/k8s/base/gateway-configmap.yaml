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
    # nginx in front of mugl-server replicas: an L7 load balancer for both of the
    # service's protocols.
    #   gRPC (HTTP/2, h2c prior knowledge): every call is balanced on its own
    #     (nginx opens or reuses one upstream connection per call in flight), so
    #     one long-lived client connection is spread over all replicas.
    #   HTTP/JSON (HTTP/1.1: curl, browsers, scripts; docs/http.md): a second
    #     server block, since HTTP/1.1 clients cannot speak the first one's h2c.
    #     Every request is balanced on its own over the replicas' --http_address
    #     ports; streamed motions (NDJSON, SSE, length-delimited protobuf) pass
    #     through unbuffered, each as soon as the replica writes it.
    #
    # One file for every use; it is an http-context file, rendered by envsubst
    # with exactly these variables:
    #   MUGL_LISTEN                 gRPC: what to listen on: "8080", "127.0.0.1:18080"
    #   MUGL_UPSTREAM_SERVERS       the replicas' gRPC ports, as upstream "server"
    #                               directives:
    #                                 compose: "server mugl:50051 resolve;"
    #                                 test:    "server 127.0.0.1:40001; server ..."
    #   MUGL_HTTP_LISTEN            HTTP/JSON: what to listen on: "8081",
    #                               "127.0.0.1:18081"
    #   MUGL_HTTP_UPSTREAM_SERVERS  the replicas' HTTP ports (--http_address), the
    #                               same way:
    #                                 compose: "server mugl:8080 resolve;"
    #                                 test:    "server 127.0.0.1:40011; server ..."
    #   MUGL_RESOLVER               a "resolver" directive for "resolve" servers
    #                               (nginx 1.27.3 or later re-resolves the name, so
    #                               scaled replicas join and leave), or empty
    # Users of it:
    #   deploy/compose/compose.yaml      the nginx image renders
    #                                    /etc/nginx/templates/*.template
    #   deploy/k8s/base/gateway.yaml     the same text in a ConfigMap (a test
    #                                    checks that it is byte for byte this file)
    #   tests/deploy/replicas_test.sh    Debian's nginx on loopback
    #
    # What gRPC clients see:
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
    #
    # What HTTP clients see:
    #   - Every path (POST /v1/motions:generate, GET /v1/actions, /v1/model,
    #     /healthz, /readyz, the playground at /) is passed to a replica, and the
    #     replica's answer, errors included ({"code": ..., "message": ...} with
    #     its HTTP status and Retry-After), reaches the client unchanged.
    #   - Every endpoint is idempotent (a POST /v1/motions:generate is too: its
    #     motions are a function of the request alone), so a request whose
    #     replica refuses the connection, fails or times out before answering,
    #     or answers 503 (draining, no model loaded; nothing generated) is passed
    #     to the next replica (proxy_next_upstream ... non_idempotent), invisibly.
    #     429 (the replica is full) and 504 (the request's own deadline) are not
    #     retried: they reach the client, which backs off.
    #   - A stream cut after its replica started answering ends without its
    #     terminating chunk (curl: "transfer closed"); clients retry it whole.
    #   - No replica answered: 503 with Retry-After and
    #     {"code":"UNAVAILABLE","message":"no mugl-server replica answered"}.
    #   - A body over 64 KiB: 413 with the replica's own JSON error object.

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

    # --- HTTP/JSON ----------------------------------------------------------------

    upstream mugl_http {
        zone mugl_http 256k;
        ${MUGL_HTTP_UPSTREAM_SERVERS}
        # Idle upstream connections kept for reuse, per worker. Few: each costs
        # the replica a socket (its I/O threads serve every connection) and it
        # closes idle ones itself. Closed before the replica's own 5 s keep-alive
        # timeout, so nginx never reuses one the replica is closing; at most the
        # replica's 1000 requests per connection.
        keepalive 16;
        keepalive_requests 1000;
        keepalive_timeout 4s;
    }

    log_format mugl_http '$remote_addr [$time_local] "$request" $status '
                         'bytes=$body_bytes_sent '
                         'upstream=$upstream_addr upstream_status=$upstream_status '
                         'request_time=$request_time';

    server {
        listen ${MUGL_HTTP_LISTEN};
        access_log /dev/stdout mugl_http;

        keepalive_requests 1000;
        keepalive_timeout 75s;
        # Requests are small (the replica refuses more than 64 KiB too). nginx
        # reads the whole body before it picks a replica (request buffering on),
        # so a request can be resent to the next one.
        client_max_body_size 64k;

        # Streamed motions go to the client as the replica writes them.
        proxy_buffering off;
        proxy_http_version 1.1;
        # Keep upstream connections open (no "Connection: close").
        proxy_set_header Connection "";
        proxy_set_header Host $host;
        proxy_set_header X-Forwarded-For $proxy_add_x_forwarded_for;
        proxy_set_header X-Forwarded-Proto $scheme;
        # As gRPC's: a stream may be quiet while its motions are queued.
        proxy_read_timeout 120s;
        proxy_send_timeout 120s;
        proxy_connect_timeout 2s;
        proxy_next_upstream error timeout http_503 non_idempotent;
        proxy_next_upstream_tries 3;
        proxy_next_upstream_timeout 10s;
        proxy_socket_keepalive on;

        location / {
            proxy_pass http://mugl_http;
            # nginx's own errors only (no replica answered); a replica's error
            # responses pass unchanged (proxy_intercept_errors is off).
            error_page 502 503 504 = @unavailable;
            error_page 413 = @too_large;
        }

        location @unavailable {
            default_type application/json;
            add_header Retry-After 1 always;
            return 503 '{"code":"UNAVAILABLE","message":"no mugl-server replica answered"}';
        }

        location @too_large {
            default_type application/json;
            return 413 '{"code":"RESOURCE_EXHAUSTED","message":"body: larger than 65536 bytes"}';
        }
    }
