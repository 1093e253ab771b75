"""The jinja2 templates of glide's HTML reports (installed with the wheel as ``glidecore.templates``)."""
