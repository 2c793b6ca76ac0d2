# `make demo`: set up and render the default scene. `make test`: set up and run every test.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test povray clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

demo: $(STAMP)
	mkdir -p out
	$(BIN)/whitted render scenes/whitted.usda --res 640 480 --spp 4 -o out/whitted.exr -o out/whitted.png
	@echo "The demo image is in out/whitted.png (linear EXR: out/whitted.exr)."

# POV-Ray is the second engine every scene is checked against (Debian package povray).
povray:
	@command -v povray >/dev/null 2>&1 || { \
	  echo "installing POV-Ray (apt-get install povray)"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq povray >/dev/null; }

test: $(STAMP) povray
	$(BIN)/python -m pytest -q

clean:
	rm -rf $(VENV) out .pytest_cache
