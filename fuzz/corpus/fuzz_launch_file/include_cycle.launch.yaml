launch:
- include: {file: $(dirname)/cycle.launch.yaml}
