# The docs site: `make docs` builds it strictly into build/site (tests/docs build and check it).
site_name: spikenav
site_description: Spiking Wavefront Planner with E-prop delay learning (Espino, Bain, Krichmar 2024)
site_url: ""
docs_dir: docs
site_dir: build/site
strict: true
# The API pages are written at build time by docs/hooks/gen_api.py (not docs themselves).
exclude_docs: |
  /hooks/

theme:
  name: material
  font: false        # no Google Fonts: the site works offline, and the browser test sees no failed request
  features:
    - navigation.sections
    - navigation.indexes
    - navigation.prune
    - search.highlight
    - content.code.copy

nav:
  - Home: index.md
  - Guides:
      - Quickstart: guides/quickstart.md
      - Your own robot (ROS 1, ROS 2, bags): guides/robot.md
      - Your own Nav2 map: guides/nav2-map.md
      - Reproducing the paper: guides/reproduce.md
      - Neuromorphic export (NIR): guides/neuromorphic.md
  - Design:
      - Architecture: architecture.md
      - Modelling choices: modelling.md
      - The robot pipeline: robot.md
      - ROS 2: ros2.md
      - NIR and backends: nir.md
  - API reference: reference/

plugins:
  - search
  - gen-files:
      scripts:
        - docs/hooks/gen_api.py
  - literate-nav:
      nav_file: SUMMARY.md
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            docstring_options:
              warn_missing_types: false
            extensions:
              - docs/hooks/sphinx_roles.py
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            filters: ["!^_"]
            show_submodules: false
            heading_level: 1
            merge_init_into_class: true
            separate_signature: false
            show_signature_annotations: false

markdown_extensions:
  - admonition
  - attr_list
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.inlinehilite
