# pocketd-ingress: pocketd's pods admit connections on the gRPC port (TLS,
# bearer tokens) and the metrics port only; everything else coming in is
# dropped (once a NetworkPolicy selects a pod, what no policy allows is
# denied). From any source: narrow `from` to your frontends' and Prometheus'
# namespaces if you can. The probes are exec probes inside the container
# (loopback), which no policy filters. Outgoing traffic is not restricted
# (pocketd opens no connection of its own).
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: pocketd-ingress
  labels:
    app.kubernetes.io/name: pocketd
    app.kubernetes.io/part-of: pocketing
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: pocketd
  policyTypes:
    - Ingress
  ingress:
    - ports:
        - port: grpc
          protocol: TCP
        - port: metrics
          protocol: TCP
