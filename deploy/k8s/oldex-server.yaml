# oldex-server on Kubernetes: one replica (the embedded SQLite store has one writer), its store
# on a persistent volume, a Service for robots and clients, probes on gRPC health.
#   docker build -f deploy/docker/Dockerfile -t registry.example/oldex:0.1.0 .
#   kubectl apply -f deploy/k8s/oldex-server.yaml
apiVersion: v1
kind: ConfigMap
metadata:
  name: oldex-server
  labels: {app.kubernetes.io/name: oldex-server}
data:
  server.txtpb: |
    log_level: "info"
    drain_seconds: 10
    limits { max_sequences_per_request: 10000 }
---
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: oldex-store
  labels: {app.kubernetes.io/name: oldex-server}
spec:
  accessModes: [ReadWriteOnce]
  resources:
    requests:
      storage: 10Gi
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: oldex-server
  labels: {app.kubernetes.io/name: oldex-server}
spec:
  replicas: 1
  # Never two servers on one SQLite file: the old pod stops before the new one starts.
  strategy:
    type: Recreate
  selector:
    matchLabels: {app.kubernetes.io/name: oldex-server}
  template:
    metadata:
      labels: {app.kubernetes.io/name: oldex-server}
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 999
        fsGroup: 999
      terminationGracePeriodSeconds: 30
      containers:
        - name: oldex-server
          image: registry.example/oldex:0.1.0
          # Plaintext inside the cluster (kubelet's gRPC probes cannot speak TLS): terminate TLS
          # at the ingress or mesh, or mount certificates and set tls {} in the ConfigMap and
          # drop --allow-insecure (docs/security.md).
          args: ["--config", "/etc/oldex/server.txtpb", "--listen", "0.0.0.0:50051", "--allow-insecure",
                 "--metrics-listen", "0.0.0.0:9464", "--data-dir", "/var/lib/oldex"]
          ports:
            - {name: grpc, containerPort: 50051}
            - {name: metrics, containerPort: 9464}
          # NOT_SERVING while the sessions load and while draining: not ready, still alive.
          readinessProbe:
            grpc: {port: 50051}
            periodSeconds: 5
          livenessProbe:
            grpc: {port: 50051, service: "oldex.v1.Learner"}
            # Loading a large store takes time (docs/server.md has the restart figures).
            initialDelaySeconds: 60
            periodSeconds: 10
            failureThreshold: 6
          startupProbe:
            grpc: {port: 50051}
            periodSeconds: 5
            failureThreshold: 120
          resources:
            requests: {cpu: "1", memory: 512Mi}
            limits: {memory: 4Gi}
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: [ALL]}
          volumeMounts:
            - {name: store, mountPath: /var/lib/oldex}
            - {name: config, mountPath: /etc/oldex, readOnly: true}
      volumes:
        - name: store
          persistentVolumeClaim: {claimName: oldex-store}
        - name: config
          configMap: {name: oldex-server}
---
apiVersion: v1
kind: Service
metadata:
  name: oldex-server
  labels: {app.kubernetes.io/name: oldex-server}
spec:
  selector: {app.kubernetes.io/name: oldex-server}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc, appProtocol: grpc}
    - {name: metrics, port: 9464, targetPort: metrics}
