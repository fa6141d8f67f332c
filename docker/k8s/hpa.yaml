# pocketd-cpu: scales pocketd on CPU. A busy replica runs --workers solver
# threads at 100% each, so average utilization of the CPU request tracks how
# many workers are busy; 70% adds replicas before every worker is taken and
# jobs start to queue.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: pocketd-cpu
  labels:
    app.kubernetes.io/name: pocketd
    app.kubernetes.io/part-of: pocketing
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: pocketd
  minReplicas: 2
  maxReplicas: 10
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    scaleUp:
      stabilizationWindowSeconds: 0
      policies:
        - type: Pods
          value: 2
          periodSeconds: 30
    # Jobs are short and bursty; wait before removing replicas (each removal
    # drains its pod within the grace period).
    scaleDown:
      stabilizationWindowSeconds: 300
      policies:
        - type: Pods
          value: 1
          periodSeconds: 60
