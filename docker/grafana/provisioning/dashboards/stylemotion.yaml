apiVersion: 1
providers:
  - name: stylemotion
    folder: StyleMotion
    type: file
    options:
      path: /var/lib/grafana/dashboards
