# pocketd Deployment: stateless replicas; each job runs on one replica, so
# throughput grows with replicas (see docs/deployment.md).
#
# Sizing (measured peak RSS, docker/measure-memory.sh): about 21 MiB per
# process plus, per running job, 14 bytes per grid node (SCHEME_EXACT; 18 on
# spline boundaries; 10 for axis and multi_stencil). One pod: 2 CPUs, 1 GiB.
#   --workers=2                    one solver thread per CPU
#   --queue=4                      2 x workers; beyond, RESOURCE_EXHAUSTED,
#                                  which clients retry on another replica
#   --max-grid-nodes=16777216      4096^2: 2 jobs x 18 B x 16.8 M = 604 MiB
#   --max-request-bytes=4194304    waiting requests (queue 4 + validation 64
#                                  + 2 running) hold at most 280 MiB
#   20 + 604 + 280 = 904 MiB < 1 GiB.
#   --retain-march-memory (default 512 MiB) keeps finished jobs' grid arrays
#   within the larger of 512 MiB and what running jobs' arrays hold (a
#   reused array at most 1/8 over its need): at most 71 MiB more, 975 MiB.
#
# Security (docs/deployment.md): TLS from the Secret pocketd-tls (tls.crt,
# tls.key, ca.crt; e.g. cert-manager's, or kubectl create secret generic),
# re-read by pocketd when Kubernetes updates the files; bearer tokens from the
# Secret pocketd-tokens (key tokens; pocketd re-reads it on SIGHUP, or roll
# the Deployment). The certificate must name the Service's DNS names, which
# clients dial, and localhost, which the probes dial. The probes are exec
# probes running the image's `pocket health` over TLS: the kubelet's gRPC
# probes cannot do TLS. Health stays open to them (no --auth-health).
# Metrics on 9090 (plain HTTP, GET /metrics), scraped through the pod
# annotations; networkpolicy.yaml admits only the gRPC and metrics ports.
# tests/deploy/manifests_test.py checks the ports, probes, mounts and grace
# period against pocketd's flags and runs pocketd and the probes with these
# arguments.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: pocketd
  labels:
    app.kubernetes.io/name: pocketd
    app.kubernetes.io/part-of: pocketing
spec:
  replicas: 2
  revisionHistoryLimit: 5
  selector:
    matchLabels:
      app.kubernetes.io/name: pocketd
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxSurge: 1
      maxUnavailable: 0
  template:
    metadata:
      labels:
        app.kubernetes.io/name: pocketd
        app.kubernetes.io/part-of: pocketing
      # Prometheus' kubernetes-pods scrape job reads these.
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9090"
        prometheus.io/path: /metrics
    spec:
      # preStop 5 s + --grace 30 s + stream flush and cancellation (a few s),
      # with margin: the kubelet's SIGKILL must never cut a drain short.
      terminationGracePeriodSeconds: 45
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        # The Secret volumes' files are group 10001 (mode 0440).
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: pocketd
          image: pocketing/pocketd:0.1.0
          imagePullPolicy: IfNotPresent
          # Appended to the image's ENTRYPOINT (pocketd --listen 0.0.0.0:50051).
          args:
            - --workers=2
            - --queue=4
            - --max-grid-nodes=16777216
            - --max-request-bytes=4194304
            - --grace=30
            - --log-level=info
            - --log-format=json
            - --tls-cert=/etc/pocketd/tls/tls.crt
            - --tls-key=/etc/pocketd/tls/tls.key
            - --auth-tokens=/etc/pocketd/tokens/tokens
            - --metrics-listen=0.0.0.0:9090
          ports:
            - name: grpc
              containerPort: 50051
              protocol: TCP
            - name: metrics
              containerPort: 9090
              protocol: TCP
          volumeMounts:
            - name: tls
              mountPath: /etc/pocketd/tls
              readOnly: true
            - name: tokens
              mountPath: /etc/pocketd/tokens
              readOnly: true
          resources:
            requests:
              cpu: "2"
              memory: 1Gi
            limits:
              cpu: "2"
              memory: 1Gi
          # grpc.health.v1 over TLS: the named service turns NOT_SERVING as
          # soon as a drain starts, so the pod leaves the endpoints before it
          # stops.
          readinessProbe:
            exec:
              command: ["pocket", "health", "--server", "127.0.0.1:50051",
                        "--tls-ca", "/etc/pocketd/tls/ca.crt", "--tls-server-name", "localhost",
                        "--service", "pocketing.v1.PocketingService", "--timeout", "2"]
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 2
            successThreshold: 1
          # The server as a whole (""). The kubelet does not run liveness
          # probes on a terminating pod, so a drain is not mistaken for a hang.
          livenessProbe:
            exec:
              command: ["pocket", "health", "--server", "127.0.0.1:50051",
                        "--tls-ca", "/etc/pocketd/tls/ca.crt", "--tls-server-name", "localhost",
                        "--timeout", "4"]
            initialDelaySeconds: 5
            periodSeconds: 10
            timeoutSeconds: 5
            failureThreshold: 3
          lifecycle:
            # Endpoints and client resolvers learn of the termination a little
            # late; keep serving meanwhile, then SIGTERM starts the drain.
            preStop:
              exec:
                command: ["sleep", "5"]
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
      volumes:
        - name: tls
          secret:
            secretName: pocketd-tls
            defaultMode: 0440
            items:
              - key: tls.crt
                path: tls.crt
              - key: tls.key
                path: tls.key
              - key: ca.crt
                path: ca.crt
        - name: tokens
          secret:
            secretName: pocketd-tokens
            defaultMode: 0440
            items:
              - key: tokens
                path: tokens
