# MLflow in an embedded SQLite file, results/mlflow.db (no server). Point tracking.uri at a
# server (http://host:5000) or another database to log elsewhere; tracking.enabled=false logs nothing.
defaults:
  - tracking_schema
  - _self_
enabled: true
uri: null
log_checkpoint: true
