# StyleMotion on Kubernetes: a Deployment of servers, a headless Service for
# client-side load balancing (gRPC's round_robin over the pods' addresses), and an
# HPA on live sessions per pod. docs/deploy.md says how sessions move when pods go.
# Checked by tests/deploy/deploy_files_test.py; no cluster runs in CI.
apiVersion: v1
kind: Secret
metadata:
  name: stylemotion-tokens
type: Opaque
stringData:
  # TENANT TOKEN lines (server/tenant_tokens.h); replace before deploying.
  tokens.txt: |
    example-tenant replace-this-token-before-use
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: stylemotion
  labels: {app: stylemotion}
spec:
  replicas: 2
  selector:
    matchLabels: {app: stylemotion}
  template:
    metadata:
      labels: {app: stylemotion}
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9464"
    spec:
      # SIGTERM drains for --drain_seconds, then --shutdown_grace_seconds.
      terminationGracePeriodSeconds: 45
      containers:
        - name: server
          image: stylemotion:latest
          args:
            - --address=0.0.0.0:50051
            - --models_dir=models/trained
            - --metrics_address=0.0.0.0:9464
            - --auth_tokens_file=/etc/stylemotion/tokens.txt
            - --drain_seconds=30
            - --shutdown_grace_seconds=5
            # Long streams reconnect within an hour and spread over new pods.
            - --max_connection_age_seconds=3600
            - --max_connection_age_grace_seconds=600
          command: [build/server/stylemotion-server]
          ports:
            - {name: grpc, containerPort: 50051}
            - {name: metrics, containerPort: 9464}
          # The standard gRPC health service: NOT_SERVING while draining, so the
          # pod leaves the Service's endpoints before its sessions end.
          readinessProbe:
            grpc: {port: 50051}
            periodSeconds: 2
          livenessProbe:
            grpc: {port: 50051}
            periodSeconds: 10
            failureThreshold: 6
          lifecycle:
            preStop:
              # A moment for the endpoint removal to reach clients' resolvers
              # before SIGTERM starts the drain.
              exec: {command: [sleep, "3"]}
          resources:
            requests: {cpu: "2", memory: 256Mi}
            limits: {memory: 512Mi}
          volumeMounts:
            - {name: tokens, mountPath: /etc/stylemotion, readOnly: true}
      volumes:
        - name: tokens
          secret: {secretName: stylemotion-tokens}
---
apiVersion: v1
kind: Service
metadata:
  name: stylemotion
spec:
  clusterIP: None  # headless: DNS returns every pod, clients balance
  selector: {app: stylemotion}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc}
    - {name: metrics, port: 9464, targetPort: metrics}
---
# Scales on live sessions per pod (the Prometheus adapter must expose
# stylemotion_sessions_active as a pods metric).
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: stylemotion
spec:
  scaleTargetRef: {apiVersion: apps/v1, kind: Deployment, name: stylemotion}
  minReplicas: 2
  maxReplicas: 10
  metrics:
    - type: Pods
      pods:
        metric: {name: stylemotion_sessions_active}
        target: {type: AverageValue, averageValue: "48"}
