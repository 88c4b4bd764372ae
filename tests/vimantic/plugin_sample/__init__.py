"""A tiny task plugin, made visible as installed by the plugin tests (never installed in the venv)."""
