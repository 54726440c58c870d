# The documentation site: `make docs` builds it into site/ (strict: a broken link or a missing
# reference fails the build); `tests/test_docs.py` builds it the same way.
site_name: base-placement
site_description: Plan where a mobile manipulator parks its base to pick up an object, then carry the pick out.
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks/
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - toc.follow
  palette:
    - scheme: default
      primary: teal
hooks:
  - docs/hooks/generate.py
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            heading_level: 2
            filters: ["!^_"]
            show_signature_annotations: true
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Concepts: concepts.md
  - Your robot: your-robot.md
  - Simulator: simulator.md
  - Perception: perception.md
  - Gestures: gestures.md
  - ROS 1 and ROS 2: ros.md
  - Experiments: experiments.md
  - Recording and viewing: recording.md
  - Reproducing the numbers: reproducing.md
  - Performance: performance.md
  - Development: development.md
  - CLI reference: cli.md
  - Python API:
      - Overview: api/index.md
      - Core: api/core.md
      - Pipeline: api/pipeline.md
      - Input and output: api/io.md
      - Robots: api/robots.md
      - Perception: api/perception.md
      - Gestures: api/gesture.md
      - Simulator: api/sim.md
      - Experiments: api/campaign.md
      - ROS: api/ros.md
      - Recording: api/record.md
