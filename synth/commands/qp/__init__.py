"""The command QP: built as data (:mod:`.build` over scenarios, :mod:`.nominal` at control rate, :mod:`.batch` for
many one-contact states), solved by a backend (:mod:`.backends`), checked (:mod:`.kkt`), and the tracking
synthesizer that uses them (:mod:`.tracking`)."""
