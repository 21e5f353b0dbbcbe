# The documentation site: `mkdocs build --strict` (tests/test_docs_site.py builds it and opens pages in
# headless Chromium); `mkdocs serve` to read it while writing. docs/results/ is generated
# (scripts/make_results.sh, snake-mj report); docs/hooks.py adds its pages to the navigation.
site_name: snake_mj
site_description: A MuJoCo benchmark for the control of planar snake robots (Mukherjee, Kar, Mukherjee 2021)
site_url: ""
docs_dir: docs
use_directory_urls: false   # pages are .html files: the built site also reads from file:// offline
exclude_docs: |
  screenshots/
  hooks.py
theme:
  name: material
  font: false               # no web fonts: the site renders offline
  features:
    - navigation.sections
    - navigation.indexes
    - content.code.copy
  palette:
    primary: teal
hooks:
  - docs/hooks.py
extra_css:
  - stylesheets/extra.css
markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_signature_annotations: true
            separate_signature: false
            members_order: source
            heading_level: 3
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Scenarios: scenarios.md
  - Robots and controllers:
      - chapters/index.md
      - Chapter 1 and §5.2, the side examples: chapters/ch1.md
      - Chapter 2, SMC and ASMC: chapters/ch2.md
      - Chapter 3, TDC: chapters/ch3.md
      - Chapter 4, ARTDC: chapters/ch4.md
      - Chapter 5, flatness: chapters/ch5.md
      - Chapter 6, the channel: chapters/ch6.md
      - Coulomb scale κ: chapters/kappa.md
      - Writing your own controller: own-controller.md
  - Perturbations: perturbations.md
  - Benchmark:
      - Tasks and score: benchmark.md
      - Leaderboard: leaderboard.md
      - Tuning: tuning.md
      - Learned baselines (PPO, SAC): learning.md
  - Sweeps and executors: sweeps.md
  - Environments (dm_env, Gymnasium): environments.md
  - Recordings (rerun): recordings.md
  - Model fidelity: fidelity.md
  - Figure readings: readings.md
  - Performance: performance.md
  - Compiled kernels: kernels.md
  - Modelling decisions: decisions.md
  - Units and conventions: units.md
  - Code layout: layout.md
  - Python API:
      - Using it: api.md
      - Reference: reference.md
  - Results: results/index.md
