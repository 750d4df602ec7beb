# kubectl apply -k deploy/k8s   (KEDA must be installed for the ScaledObject)
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - namespace.yaml
  - redis.yaml
  - api.yaml
  - worker.yaml
images:
  - name: wavequad-server
    newName: wavequad-server
    newTag: latest
