# oldex-server replicated on Kubernetes: several servers on one PostgreSQL (docs/server.md,
# "Several servers").  Each session is served by the one server holding its lease; a server
# asked for another's session answers with that server's address (trailing metadata
# oldex-owner), which must be reachable by clients: each pod advertises its stable StatefulSet
# name through the headless Service.  A dead pod's sessions are taken over by another pod once
# their leases expire (--lease-seconds).
#
# Needs a PostgreSQL reachable as oldex-postgres:5432 (a managed database, or your own
# StatefulSet), a database `oldex` owned by user `oldex`, and its password in the Secret below.
#   kubectl create secret generic oldex-postgres --from-literal=password=…
#   kubectl apply -f deploy/k8s/oldex-replicated.yaml
# Clients connect to the oldex-server Service (any pod) or through Envoy (deploy/envoy), which
# hashes on the oldex-session header so most calls reach the owner without a redirect.
apiVersion: v1
kind: ConfigMap
metadata:
  name: oldex-server-replicated
  labels: {app.kubernetes.io/name: oldex-server-replicated}
data:
  server.txtpb: |
    log_level: "info"
    drain_seconds: 10
    store: "postgresql://oldex@oldex-postgres:5432/oldex?connect_timeout=5"
    lease_seconds: 10
    checkpoint_every: 5000
    limits { max_sequences_per_request: 10000 }
---
apiVersion: v1
kind: Service
metadata:
  name: oldex-peers  # headless: a stable DNS name per pod, for redirects
  labels: {app.kubernetes.io/name: oldex-server-replicated}
spec:
  clusterIP: None
  publishNotReadyAddresses: true
  selector: {app.kubernetes.io/name: oldex-server-replicated}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc, appProtocol: grpc}
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: oldex-server
  labels: {app.kubernetes.io/name: oldex-server-replicated}
spec:
  replicas: 3
  serviceName: oldex-peers
  # Pods may start and stop in any order: leases, not pod order, decide who serves a session.
  podManagementPolicy: Parallel
  selector:
    matchLabels: {app.kubernetes.io/name: oldex-server-replicated}
  template:
    metadata:
      labels: {app.kubernetes.io/name: oldex-server-replicated}
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 999
      terminationGracePeriodSeconds: 30
      containers:
        - name: oldex-server
          image: registry.example/oldex:0.1.0
          env:
            - name: POD_NAME
              valueFrom: {fieldRef: {fieldPath: metadata.name}}
            - name: PGPASSWORD
              valueFrom: {secretKeyRef: {name: oldex-postgres, key: password}}
          # Plaintext inside the cluster (kubelet's gRPC probes cannot speak TLS): terminate TLS
          # at the ingress or mesh, or mount certificates and set tls {} in the ConfigMap and
          # drop --allow-insecure (docs/security.md).
          args: ["--config", "/etc/oldex/server.txtpb", "--listen", "0.0.0.0:50051", "--allow-insecure",
                 "--advertise", "$(POD_NAME).oldex-peers:50051",
                 "--metrics-listen", "0.0.0.0:9464", "--data-dir", "/tmp/oldex"]
          ports:
            - {name: grpc, containerPort: 50051}
            - {name: metrics, containerPort: 9464}
          readinessProbe:
            grpc: {port: 50051}
            periodSeconds: 5
          livenessProbe:
            grpc: {port: 50051, service: "oldex.v1.Learner"}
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
            - {name: config, mountPath: /etc/oldex, readOnly: true}
            - {name: scratch, mountPath: /tmp/oldex}
      volumes:
        - name: config
          configMap: {name: oldex-server-replicated}
        - name: scratch  # nothing is stored here: the store is PostgreSQL
          emptyDir: {}
---
apiVersion: v1
kind: Service
metadata:
  name: oldex-server
  labels: {app.kubernetes.io/name: oldex-server-replicated}
spec:
  selector: {app.kubernetes.io/name: oldex-server-replicated}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc, appProtocol: grpc}
    - {name: metrics, port: 9464, targetPort: metrics}
