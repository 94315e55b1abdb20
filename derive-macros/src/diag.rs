//! Locations in the macro input and the collection of compile errors.

use std::fmt::Display;

use proc_macro2::{Punct, Spacing, Span, TokenStream, TokenTree};

/// Where a value was written in the macro input: the first and last token it spans, and its
/// place in reading order (so that errors can be reported top to bottom).
///
/// This is the location type of [`armdyn_model::RawModel`] for the macro. It is a range of
/// tokens rather than a single `Span` because a value may be several tokens (`-1`,
/// `cylinder { radius: 0.04 }`), and a `Span` cannot be joined on stable Rust; an error over a
/// range is reported like `syn::Error::new_spanned` does.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Loc {
    start: Span,
    end: Span,
    /// Position in reading order.
    pub(crate) order: u32,
}

impl Loc {
    /// An error with `message` covering this location.
    pub(crate) fn error(&self, message: impl Display) -> syn::Error {
        let mut start = Punct::new('.', Spacing::Alone);
        start.set_span(self.start);
        let mut end = Punct::new('.', Spacing::Alone);
        end.set_span(self.end);
        let range: TokenStream = [TokenTree::Punct(start), TokenTree::Punct(end)]
            .into_iter()
            .collect();
        syn::Error::new_spanned(range, message.to_string())
    }
}

/// Hands out locations in reading order.
#[derive(Default)]
pub(crate) struct Locator {
    next: u32,
}

impl Locator {
    /// The location of the tokens `tokens` (at `fallback` when there are none).
    pub(crate) fn tokens(&mut self, tokens: &[TokenTree], fallback: Span) -> Loc {
        let start = tokens.first().map_or(fallback, TokenTree::span);
        let end = tokens.last().map_or(start, TokenTree::span);
        self.range(start, end)
    }

    /// The location of one span.
    pub(crate) fn span(&mut self, span: Span) -> Loc {
        self.range(span, span)
    }

    fn range(&mut self, start: Span, end: Span) -> Loc {
        let order = self.next;
        self.next += 1;
        Loc { start, end, order }
    }
}

/// Every error found so far, to be reported together.
#[derive(Default)]
pub(crate) struct Diagnostics {
    errors: Vec<(u32, syn::Error)>,
}

impl Diagnostics {
    /// Records `message` at `loc`.
    pub(crate) fn at(&mut self, loc: Loc, message: impl Display) {
        self.errors.push((loc.order, loc.error(message)));
    }

    /// Records an error with its place in reading order.
    pub(crate) fn push(&mut self, order: u32, error: syn::Error) {
        self.errors.push((order, error));
    }

    /// Whether nothing was recorded.
    pub(crate) fn is_empty(&self) -> bool {
        self.errors.is_empty()
    }

    /// All errors in reading order, combined into one (`None` when there are none).
    pub(crate) fn into_error(mut self) -> Option<syn::Error> {
        // Stable: errors at the same place keep the order in which they were found.
        self.errors.sort_by_key(|(order, _)| *order);
        self.errors
            .into_iter()
            .map(|(_, e)| e)
            .reduce(|mut all, e| {
                all.combine(e);
                all
            })
    }
}
