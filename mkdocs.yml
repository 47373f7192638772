# The documentation site: `.venv/bin/mkdocs build --strict` (CI: tests/docs/test_docs_build.py).
# Offline: no web fonts, no CDN assets, no plugin that fetches anything.
site_name: msds-cosim
site_description: >-
  A magnetically suspended dual-rotor system (FE dual rotor, NMCM magnetic bearings,
  PID controller) as FMI 2.0 co-simulation units
docs_dir: docs
site_dir: site
use_directory_urls: false
exclude_docs: |
  hooks/
  gallery/*.py

validation:  # every kind of bad link is a warning, so an error under --strict
  omitted_files: warn
  not_found: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

theme:
  name: material
  font: false
  features:
    - navigation.sections
    - navigation.top
    - navigation.footer
    - search.highlight
    - content.code.copy
    - toc.follow

hooks:
  - docs/hooks/reference_pages.py

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            docstring_section_style: table
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_symbol_type_heading: true
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: false
            merge_init_into_class: true
            members_order: source
            filters: ["!^_"]
            heading_level: 3
            show_if_no_docstring: false
            extensions:
              - docs/hooks/rst_markup.py:ReSTMarkup

markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - footnotes
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.superfences
  - pymdownx.tabbed:
      alternate_style: true
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - User guide:
      - Scenarios and results: guide/scenarios.md
      - Sweeps and the paper: guide/sweeps-and-paper.md
      - The co-simulation units: guide/units.md
      - The FMUs in another tool: guide/fmus-in-other-tools.md
      - Other engines: guide/other-engines.md
      - Your own controller FMU: guide/own-controller.md
      - Hardware-in-the-loop: guide/hardware-in-the-loop.md
      - Rating the controller: guide/rating-the-controller.md
      - The FEM check: guide/fem-check.md
      - When things go wrong: guide/when-things-go-wrong.md
      - Numerical choices: guide/numerical-choices.md
      - Results of the default runs: guide/results.md
  - Examples: examples.md
  - Gallery: gallery.md
  - Reference:
      - Python API: reference/api.md
      - Scenario-file keys: reference/scenario-keys.md
      - Model-file keys: reference/model-keys.md
      - Command line: reference/cli.md
  - Development: development.md
  - Changelog: changelog.md
