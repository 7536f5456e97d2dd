"""gcs_cli: see README.md."""
