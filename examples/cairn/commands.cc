#include "commands.h"

void RegisterExtraCommands(CLI::App* app) {
  (void)app;  // Commands register here, one line each (e.g. RegisterSimCommand(app)).
  RegisterSimCommand(app);
  RegisterRunCommand(app);
  RegisterDemoCommand(app);
  RegisterVocabCommand(app);
}
