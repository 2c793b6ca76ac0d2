"""Cross-renderer regression: metrics, gates, reports, the suite runner."""
