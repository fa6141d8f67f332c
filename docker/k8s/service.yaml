# pocketd-headless: a headless Service (no cluster IP): DNS returns one A
# record per ready pod, so a gRPC client with the round_robin policy and the
# target dns:///pocketd-headless.<namespace>.svc.cluster.local:50051 opens a
# connection to every replica and spreads its calls over them. (A ClusterIP
# Service would balance connections, not calls: one long-lived HTTP/2
# connection would pin every job to one pod.) Alternatively, put an L7 gRPC
# proxy in front (Envoy, Linkerd, Istio, or an ingress controller with gRPC
# support) and let it balance per call; then clients dial one address.
# The metrics port is here for a ServiceMonitor or a service scrape job; the
# pod annotations (deployment.yaml) serve Prometheus' pod discovery.
apiVersion: v1
kind: Service
metadata:
  name: pocketd-headless
  labels:
    app.kubernetes.io/name: pocketd
    app.kubernetes.io/part-of: pocketing
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: pocketd
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
    - name: metrics
      port: 9090
      targetPort: metrics
      protocol: TCP
      appProtocol: http
