//! A problem with a scene, at a place in its file.

use super::param::Span;

/// A problem with a scene, at a place in its file when it came from one.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneError {
    /// The file (or a name for text that came from elsewhere).
    pub file: String,
    /// Where; line 0 when the problem has no position.
    pub span: Span,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for SceneError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.span.line > 0 {
            write!(f, "{}:{}:{}: {}", self.file, self.span.line, self.span.col, self.message)
        } else {
            write!(f, "{}: {}", self.file, self.message)
        }
    }
}

impl std::error::Error for SceneError {}

impl SceneError {
    /// The error as a compiler shows one: the message, the place, the source
    /// line (from `source`, the text of [`SceneError::file`]) and a caret
    /// under the word it points at.
    #[must_use]
    pub fn snippet(&self, source: &str) -> String {
        let Some(text) =
            (self.span.line > 0).then(|| source.lines().nth(self.span.line as usize - 1)).flatten()
        else {
            return format!("error: {}\n  --> {}\n", self.message, self.file);
        };
        let number = self.span.line.to_string();
        let pad = " ".repeat(number.len());
        let text = text.replace('\t', " ");
        let col = (self.span.col as usize).max(1) - 1;
        // The word at the column: up to a space or a delimiter, at least one character.
        let width = text
            .chars()
            .skip(col)
            .take_while(|c| !c.is_whitespace() && !"{}(),;=".contains(*c))
            .count()
            .max(1);
        format!(
            "error: {}\n{pad}--> {}:{}:{}\n{pad} |\n{number} | {text}\n{pad} | {}{}\n",
            self.message,
            self.file,
            self.span.line,
            self.span.col,
            " ".repeat(col),
            "^".repeat(width)
        )
    }
}
