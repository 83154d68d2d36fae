site_name: torchlight
site_description: Inverse lighting for architecture in PyTorch
docs_dir: docs
strict: true
theme:
  name: material
  features: [navigation.sections, content.code.copy]
hooks:
  - docs/hooks/generated.py
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.superfences
validation:
  links:
    not_found: warn
    anchors: warn
    unrecognized_links: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - User guide:
      - The studio: guide/studio.md
      - Paint specs: guide/paint-spec.md
      - Mount rules: guide/mounts.md
      - locate: guide/locate.md
      - diagnose: guide/diagnose.md
      - simulate: guide/simulate.md
      - Luminaires: guide/luminaires.md
      - export: guide/export.md
      - File formats: guide/file-formats.md
      - Built-in scenes: guide/scenes.md
      - Python API: guide/python-api.md
      - CLI reference: guide/cli.md
  - How it works:
      - Votes, contours, passes: how-it-works.md
      - Interreflections: interreflections.md
  - Design: design.md
  - Benchmarks:
      - Overview: benchmarks/index.md
      - Painted intents: benchmarks/intents.md
      - Speed at the paper's scale: benchmarks/speed.md
      - Accuracy and seeds: benchmarks/accuracy.md
      - Studio: benchmarks/studio.md
      - The paper's figures: benchmarks/paper-figures.md
  - Changelog: changelog.md
