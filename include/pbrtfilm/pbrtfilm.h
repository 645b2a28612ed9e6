// pbrtfilm's public API (stable within a major version; PBRTFILM_API_VERSION
// grows with every addition): sample dumps (pbrtfilm/dump.h) and the film in
// process (pbrtfilm/reconstruct.h).
#pragma once
#include "pbrtfilm/dump.h"
#include "pbrtfilm/reconstruct.h"
#include "pbrtfilm/version.h"
