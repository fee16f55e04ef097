# The viseme tables live in resources/ as data; they are compiled in, so the programs need no
# resource folder at run time.
thead_embed_text(viseme_tables_cpp kBuiltinVisemeTables ${THEAD_RESOURCE_DIR}/phonetics/visemes.txt)

thead_core_library(phonetics
  SOURCES src/Phoneme.cpp src/PhoneSet.cpp src/VisemeHierarchy.cpp src/Lexicon.cpp src/Syllabifier.cpp
          ${viseme_tables_cpp}
  PUBLIC_DEPS thead::base thead::labels)
